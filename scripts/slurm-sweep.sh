#!/usr/bin/env bash
# An edgran parameter sweep as a Slurm array job: array task I of N runs
# shard I/N of the sweep (the runs whose index is I modulo N) and writes
# $OUT/shard-I.csv; a job that waits for the whole array merges the shards
# into $OUT/sweep.csv, the file an unsharded sweep gives.
#
# Submit the array and the merge (from the repository folder):
#
#   scripts/slurm-sweep.sh submit
#
# Settings (environment variables, all optional):
#   SCENE       scene file                  (data/scenes/aranson2000-fig5-first-model.toml)
#   SWEEP_ARGS  what to vary and how long   (see DEFAULT_SWEEP below)
#   SHARDS      array tasks N               (8)
#   OUT         results folder              (results/sweep)
#   EDGRAN      the binary                  (edgran on PATH, else target/release/edgran)
# The usual sbatch options (--time, --partition, --cpus-per-task, ...) may be
# given after `submit`; they apply to the array tasks. Each task runs its
# shard on all the CPUs Slurm gives it (SLURM_CPUS_PER_TASK).
#
#SBATCH --job-name=edgran-sweep
#SBATCH --cpus-per-task=4
#SBATCH --time=04:00:00

set -euo pipefail

DEFAULT_SWEEP="--vary field.amplitude=2.06e5:3.1e5:9 --vary field.frequency=20,40,80 --seeds 4 --duration 2 --set grains.count=1000"
SCENE=${SCENE:-data/scenes/aranson2000-fig5-first-model.toml}
SWEEP_ARGS=${SWEEP_ARGS:-$DEFAULT_SWEEP}
SHARDS=${SHARDS:-8}
OUT=${OUT:-results/sweep}
if [[ -z "${EDGRAN:-}" ]]; then
    EDGRAN=$(command -v edgran || echo target/release/edgran)
fi
export SCENE SWEEP_ARGS SHARDS OUT EDGRAN

if [[ "${1:-}" == "submit" ]]; then
    shift
    mkdir -p "$OUT"
    job=$(sbatch --parsable --array="0-$((SHARDS - 1))" \
        --output="$OUT/slurm-%A_%a.log" "$@" "$0")
    job=${job%%;*}
    sbatch --parsable --job-name=edgran-merge --dependency="afterok:$job" \
        --output="$OUT/merge-%j.log" \
        --wrap="\"$EDGRAN\" merge \"$OUT\"/shard-*.csv -o \"$OUT/sweep.csv\""
    echo "submitted array job $job ($SHARDS shards); $OUT/sweep.csv follows when all succeed" >&2
    exit 0
fi

# An array task.
: "${SLURM_ARRAY_TASK_ID:?run this script with 'submit', or as a Slurm array job}"
# The array 0-(N-1) itself says N, whatever SHARDS was at submission.
N=$((${SLURM_ARRAY_TASK_MAX:-$((SHARDS - 1))} + 1))
if [[ "${SLURM_ARRAY_TASK_MIN:-0}" != 0 || "${SLURM_ARRAY_TASK_COUNT:-$N}" != "$N" ]]; then
    echo "the array must be --array=0-(N-1) without gaps: shard I/N is task I" >&2
    exit 2
fi
mkdir -p "$OUT"
# SWEEP_ARGS is split into words on purpose.
# shellcheck disable=SC2086
exec "$EDGRAN" sweep "$SCENE" $SWEEP_ARGS \
    --shard "$SLURM_ARRAY_TASK_ID/$N" \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" \
    -o "$OUT/shard-$SLURM_ARRAY_TASK_ID.csv"
