#!/usr/bin/env bash
# A soak test outside the suite: runs the shipped scenes and the audit
# scenes under --audit (or, with SOAK_AUDIT=0, without it: the engine's
# own finite checks and watchdog stay on), round robin over scenes and
# seeds, with and without
# the separation floor, until TARGET physical events in all (default 1e9)
# or MAX_SECONDS of wall time. Every run must end with exit 0; a failure
# is printed with its command and the soak goes on. Prints one line per
# run and a total.
#
#   scripts/soak.sh BINARY [TARGET] [MAX_SECONDS] [DURATION]
#
# e.g. nice scripts/soak.sh target/release/edgran 1e9 86400 2 > soak.log
#      SOAK_AUDIT=0 nice scripts/soak.sh target/release/edgran 1e9 14400 20
set -uo pipefail
bin=$1
target=${2:-1e9}
max_seconds=${3:-86400}
duration=${4:-2}
audit=(--audit)
[ "${SOAK_AUDIT:-1}" = 0 ] && audit=()
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
scenes=(tests/scenes/audit_*.toml data/scenes/*.toml)
total=0
runs=0
failures=0
start=$(date +%s)
seed=1
while :; do
    for scene in "${scenes[@]}"; do
        for floor in keep 0; do
            d=$duration
            # The dense audit gases make about 1e7 events per simulated
            # second under the audit: a hundredth of the duration.
            case "$scene" in *audit_dense*) d=$(awk -v d="$duration" 'BEGIN { print d / 100 }') ;; esac
            sets=(--set 'run.snapshots=[]' --seed "$seed" --duration "$d")
            [ "$floor" = 0 ] && sets+=(--set contact.min_separation_speed=0)
            summary="$work/summary.csv"
            rm -f "$summary"
            if "$bin" run "$scene" "${audit[@]}" "${sets[@]}" --summary "$summary" \
                > /dev/null 2> "$work/stderr"; then
                events=$(awk -F, '$1 == "physical_events" { print $2 }' "$summary")
                hops=$(awk -F, '$1 == "pressed_hops" { print $2 }' "$summary")
                echo "ok $scene seed=$seed floor=$floor events=$events pressed_hops=$hops"
                total=$((total + events))
            else
                failures=$((failures + 1))
                echo "FAIL $scene seed=$seed floor=$floor: $bin run $scene ${audit[*]} ${sets[*]}"
                tail -n 3 "$work/stderr" | sed 's/^/    /'
            fi
            runs=$((runs + 1))
            elapsed=$(($(date +%s) - start))
            if awk -v t="$total" -v g="$target" 'BEGIN { exit !(t >= g) }' \
                || [ "$elapsed" -ge "$max_seconds" ]; then
                echo "total: $total physical events in $runs runs, $failures failures, ${elapsed} s wall"
                exit $((failures > 0))
            fi
        done
    done
    seed=$((seed + 1))
done
