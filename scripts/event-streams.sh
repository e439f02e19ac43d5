#!/usr/bin/env bash
# Writes the event streams that a change which must not alter the physics
# keeps byte for byte: the audit scenes, every shipped scene, 10^4
# elastic spheres and a bidisperse gas.
#
#   scripts/event-streams.sh BINARY OUTDIR [--set KEY=VALUE ...]
#
# (the options after OUTDIR are passed to every run, e.g.
# `--set numerics.scan_ahead=false`)
#
# Compare two builds with `cmp`:
#   scripts/event-streams.sh old/edgran /tmp/old
#   scripts/event-streams.sh target/release/edgran /tmp/new
#   for f in /tmp/old/*.csv; do cmp "$f" "/tmp/new/${f##*/}"; done
set -euo pipefail
bin=$1
out=$2
shift 2
extra=("$@")
mkdir -p "$out"
cd "$(dirname "$0")/.."
stream() { # name scene duration
    "$bin" run "$2" --duration "$3" --set 'run.snapshots=[]' --events "$out/$1.csv" \
        ${extra[@]+"${extra[@]}"} > "$out/$1.txt" 2>&1
}
for s in tests/scenes/audit_*.toml; do
    name=$(basename "$s" .toml)
    duration=0.002
    [ "$name" = audit_dense_inelastic ] && duration=0.0005
    stream "$name" "$s" "$duration"
done
for s in data/scenes/*.toml; do
    name=$(basename "$s" .toml)
    duration=0.3
    case "$name" in letter-single-grain|dc-shuttle|drop|near-threshold-chatter) duration=2 ;; esac
    stream "$name" "$s" "$duration"
done
stream stream_elastic_10k tests/scenes/stream_elastic_10k.toml 0.001
stream stream_bidisperse tests/scenes/stream_bidisperse.toml 0.02
