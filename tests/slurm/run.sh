#!/usr/bin/env bash
# edgran under a real Slurm (docs/cluster.md): a one-node cluster on this
# machine (scripts/slurm-local.sh) and three checks, each against a run
# that Slurm had no part in.
#
#  (a) scripts/slurm-sweep.sh submit: a 2-task array and the merge that
#      waits for it; the merged file equals the unsharded `edgran sweep`,
#      byte for byte.
#  (b) `edgran run --checkpoint` as a batch job, cancelled with scancel
#      while it runs: its summary is marked interrupted and the checkpoint
#      is there; a second job runs `edgran resume --duration 0.2`; the two
#      event files concatenated (header once) equal the uninterrupted run
#      to the same end, and the resumed summary (of the whole run) is its
#      summary but for the wall times.
#  (c) the same with a job that reaches its time limit (--time=1, Slurm's
#      smallest, one minute). Slurm then sends SIGCONT and SIGTERM and,
#      KillWait (30 s) later, SIGKILL. To hold the run at a known point
#      without burning a minute of CPU and a gigabyte of events, the test
#      stops edgran with SIGSTOP once it is running; Slurm's SIGCONT at the
#      limit wakes it to handle the SIGTERM.
#
#  (d) a job with --signal=B:TERM@20 and --time=1, as docs/cluster.md
#      advises: edgran gets SIGTERM before the limit, writes its summary
#      (interrupted) and checkpoint and exits 143 of itself.
#
# Needs root (to install and start Slurm), or a cluster already started
# by scripts/slurm-local.sh. Outside CI (CI unset) a machine that cannot
# run it skips it; under CI it fails.
#
#   tests/slurm/run.sh              # the binary: $EDGRAN, else target/release/edgran
set -euo pipefail
cd "$(dirname "$0")/../.."
REPO=$PWD
EDGRAN=${EDGRAN:-${CARGO_TARGET_DIR:-target}/release/edgran}
EDGRAN=$(realpath "$EDGRAN")
SCENE=data/scenes/aranson2000-fig5-first-model.toml
# The scene of (b) and (c): 1000 grains, a far end (the jobs are stopped).
RUN_SETS=(--set grains.count=1000 --set 'run.snapshots=[]')
RESUME_FOR=0.2
T0=$SECONDS

WORK=""
LOGS=${SLURM_LOCAL_DIR:-/var/spool/slurm-local}
fail() {
    echo "FAIL: $*" >&2
    local log
    for log in "$LOGS/slurmctld.log" "$LOGS/slurmd.log"; do
        [[ -r $log ]] && { echo "--- the end of $log" >&2; tail -n 15 "$log" >&2; }
    done
    [[ -n $WORK ]] && echo "(the test's files are kept in $WORK)" >&2
    exit 1
}
skip() {
    echo "SKIPPED: $*" >&2
    [[ ${CI:-} == true ]] && exit 1
    exit 0
}
elapsed() { echo "[$((SECONDS - T0)) s] $*" >&2; }

[[ -x $EDGRAN ]] || fail "no edgran binary at $EDGRAN (cargo build --release)"
was_up=""
[[ $(scripts/slurm-local.sh status 2>/dev/null) == *"slurmd: running"* ]] && was_up=yes
if [[ -z $was_up ]]; then
    [[ $(id -u) -eq 0 ]] || skip "tests/slurm needs root to install and start a local Slurm"
    command -v slurmctld >/dev/null || command -v apt-get >/dev/null ||
        skip "tests/slurm needs Slurm installed, or apt-get to install it"
fi
WORK=$(mktemp -d "${TMPDIR:-/tmp}/edgran-slurm.XXXXXX")
mkdir -p "$WORK/a" "$WORK/b" "$WORK/c" "$WORK/d"
scripts/slurm-local.sh start
JOBS=()
# On the way out: the test's jobs cancelled (a failure may leave one
# running, or held by SIGSTOP), and the cluster stopped if it started it.
cleanup() {
    local i
    if [[ ${#JOBS[@]} -gt 0 ]]; then
        scancel "${JOBS[@]}" 2>/dev/null || true
        for ((i = 0; i < 40; i++)); do
            [[ -z $(squeue -h -j "$(IFS=,; echo "${JOBS[*]}")" 2>/dev/null) ]] && break
            sleep 1
        done
    fi
    [[ -n $was_up ]] || scripts/slurm-local.sh stop
}
trap cleanup EXIT
elapsed "cluster up"

# The state of job $1 (every task of an array): PENDING, RUNNING, COMPLETED, ...
job_states() {
    scontrol show job -o "$1" | grep -o 'JobState=[A-Z_]*' | cut -d= -f2 | sort -u | tr '\n' ' '
}
# Waits up to $2 s for job $1 to end; prints its final states.
wait_job() {
    local states i
    for ((i = 0; i < $2; i++)); do
        states=$(job_states "$1")
        if ! grep -qE 'PENDING|RUNNING|COMPLETING|CONFIGURING|SUSPENDED|REQUEUE|RESIZING' <<<"$states"; then
            echo "${states% }"
            return 0
        fi
        sleep 1
    done
    scontrol show job "$1" >&2
    fail "job $1 still '$states' after $2 s"
}
# Waits up to $2 s for file $1, written by job $4, to hold $3 bytes.
wait_size() {
    local i states
    for ((i = 0; i < $2 * 2; i++)); do
        [[ -f $1 && $(stat -c %s "$1") -ge $3 ]] && return 0
        states=$(job_states "$4")
        grep -qE 'PENDING|RUNNING|CONFIGURING' <<<"$states" ||
            fail "job $4 ended ($states) before writing $1: $(tail -n 3 "${1%/*}/run.log" 2>/dev/null)"
        sleep 0.5
    done
    fail "$1 has not reached $3 bytes after $2 s"
}
# The summary's simulated time (the JSON writes it exactly, shortest
# round-trip digits).
simulated_time() {
    sed -n 's/^ *"simulated_time": \([^,]*\),$/\1/p' "$1"
}
# Summary $1 without the fields that depend on where and how fast it ran.
physics_of() {
    grep -vE '"(wall_time|events_per_second)"' "$1"
}
# Submits a job of one core; prints its id.
submit() {
    sbatch --parsable --chdir="$REPO" --cpus-per-task=1 "$@"
}

# (c) is started first: its job waits a minute for its time limit.
c_job=$(submit --job-name=edgran-limit --time=1 --output="$WORK/c/run.log" \
    --wrap="echo \$\$ > '$WORK/c/pid'; exec '$EDGRAN' run $SCENE ${RUN_SETS[*]@Q} --duration 1000 \
        --events '$WORK/c/ev1.csv' --summary '$WORK/c/s1.json' --checkpoint '$WORK/c/run.ck'")
JOBS+=("$c_job")
# Held still once it runs, until Slurm's SIGCONT and SIGTERM at the limit.
wait_size "$WORK/c/ev1.csv" 120 1000000 "$c_job"
c_pid=$(<"$WORK/c/pid")
grep -qF "$WORK/c/run.ck" "/proc/$c_pid/cmdline" || fail "(c) process $c_pid is not the job's edgran"
kill -STOP "$c_pid"
elapsed "(c) job $c_job running, held until its time limit"
# (d) --signal=B:TERM@20: SIGTERM to the batch shell (edgran, after
# exec) 20 s before the limit. Slurm looks every 30 s and sends it
# early rather than late, so it comes 10 to 40 s after the start.
d_job=$(submit --job-name=edgran-signal --time=1 --signal=B:TERM@20 \
    --output="$WORK/d/run.log" \
    --wrap="exec '$EDGRAN' run $SCENE --set grains.count=300 --duration 1000 \
        --summary '$WORK/d/s1.json' --checkpoint '$WORK/d/run.ck'")
JOBS+=("$d_job")

# (a) The array of sweep shards and the merge.
SWEEP_ARGS="--vary field.amplitude=2.06e5:3.1e5:3 --seeds 2 --duration 0.2 --set grains.count=300"
merge_job=$(SCENE=$SCENE SWEEP_ARGS=$SWEEP_ARGS SHARDS=2 OUT=$WORK/a EDGRAN=$EDGRAN \
    scripts/slurm-sweep.sh submit --cpus-per-task=1 --time=10 2>"$WORK/a/submit.txt")
array_job=$(sed -n 's/^submitted array job \([0-9]*\) .*/\1/p' "$WORK/a/submit.txt")
[[ -n $array_job && -n $merge_job ]] || fail "(a) submission: $(cat "$WORK/a/submit.txt")"
JOBS+=("$array_job" "$merge_job")
# shellcheck disable=SC2086 # SWEEP_ARGS is words, as in the sweep script
"$EDGRAN" sweep "$SCENE" $SWEEP_ARGS -o "$WORK/a/unsharded.csv" 2>/dev/null
states=$(wait_job "$array_job" 300)
[[ $states == COMPLETED ]] || fail "(a) array job $array_job ended $states"
states=$(wait_job "$merge_job" 300)
[[ $states == COMPLETED ]] || fail "(a) merge job $merge_job ended $states"
cmp "$WORK/a/sweep.csv" "$WORK/a/unsharded.csv" ||
    fail "(a) the merged shards differ from the unsharded sweep"
elapsed "(a) passed: array job $array_job (2 shards) and merge $merge_job equal the unsharded sweep"

# The exit code Slurm recorded for job $1: 143:0 when edgran itself
# exited 143 after handling SIGTERM (0:15 or 0:9 if a signal killed it).
exit_code() {
    scontrol show job -o "$1" | grep -o 'ExitCode=[0-9:]*' | cut -d= -f2
}
# Checks a stopped run in $1 (case $2) and resumes it in a job:
# summary interrupted, checkpoint present, the resumed stream continuing
# the uninterrupted one, the whole run's summary the uninterrupted one's.
check_and_resume() {
    local dir=$1 case=$2 t_stop t_end job states
    grep -q '"interrupted": true' "$dir/s1.json" || fail "($case) the summary is not marked interrupted"
    [[ -s $dir/run.ck ]] || fail "($case) no checkpoint at $dir/run.ck"
    t_stop=$(simulated_time "$dir/s1.json")
    [[ -n $t_stop ]] || fail "($case) no simulated_time in $dir/s1.json"
    job=$(submit --job-name=edgran-resume --output="$dir/resume.log" \
        --wrap="exec '$EDGRAN' resume '$dir/run.ck' --duration $RESUME_FOR \
            --events '$dir/ev2.csv' --summary '$dir/s2.json'")
    JOBS+=("$job")
    # The uninterrupted run to the same end: resume runs to t_stop + 0.2
    # in f64; awk adds the same doubles and prints the sum exactly.
    t_end=$(awk -v a="$t_stop" -v b="$RESUME_FOR" 'BEGIN { printf "%.17g", a + b }')
    "$EDGRAN" run "$SCENE" "${RUN_SETS[@]}" --duration "$t_end" \
        --events "$dir/whole.csv" --summary "$dir/whole.json" >/dev/null 2>&1
    states=$(wait_job "$job" 300)
    [[ $states == COMPLETED ]] || fail "($case) resume job $job ended $states: $(tail -n 3 "$dir/resume.log")"
    cmp <(cat "$dir/ev1.csv"; tail -n +2 "$dir/ev2.csv") "$dir/whole.csv" ||
        fail "($case) stopped + resumed events differ from the uninterrupted run to t = $t_end s"
    diff <(physics_of "$dir/s2.json") <(physics_of "$dir/whole.json") >&2 ||
        fail "($case) the resumed run's summary differs from the uninterrupted run's"
    echo "($case) stopped at t = $t_stop s, resumed to $t_end s: $(wc -l <"$dir/whole.csv") rows as the uninterrupted run" >&2
}

# (b) scancel while it runs.
b_job=$(submit --job-name=edgran-cancel --output="$WORK/b/run.log" \
    --wrap="exec '$EDGRAN' run $SCENE ${RUN_SETS[*]@Q} --duration 1000 \
        --events '$WORK/b/ev1.csv' --summary '$WORK/b/s1.json' --checkpoint '$WORK/b/run.ck'")
JOBS+=("$b_job")
wait_size "$WORK/b/ev1.csv" 120 1000000 "$b_job"
sleep 1
scancel "$b_job"
states=$(wait_job "$b_job" 60)
[[ $states == CANCELLED ]] || fail "(b) job $b_job ended $states, not CANCELLED"
[[ $(exit_code "$b_job") == 143:0 ]] || fail "(b) job $b_job exit code $(exit_code "$b_job"), not 143:0"
check_and_resume "$WORK/b" b
elapsed "(b) passed: job $b_job cancelled by scancel, then resumed"

# (c) the time limit.
states=$(wait_job "$c_job" 300)
[[ $states == TIMEOUT ]] || fail "(c) job $c_job ended $states, not TIMEOUT: $(tail -n 3 "$WORK/c/run.log")"
[[ $(exit_code "$c_job") == 143:0 ]] || fail "(c) job $c_job exit code $(exit_code "$c_job"), not 143:0"
check_and_resume "$WORK/c" c
elapsed "(c) passed: job $c_job stopped at its time limit, then resumed"

# (d) the signal before the limit: edgran stopped and exited 143 itself
# (the job FAILED, as any non-zero exit), before the minute was up.
states=$(wait_job "$d_job" 300)
[[ $states == FAILED && $(exit_code "$d_job") == 143:0 ]] ||
    fail "(d) job $d_job ended $states, exit code $(exit_code "$d_job"), not FAILED with 143:0"
grep -q '"interrupted": true' "$WORK/d/s1.json" || fail "(d) the summary is not marked interrupted"
[[ -s $WORK/d/run.ck ]] || fail "(d) no checkpoint at $WORK/d/run.ck"
d_run=$(scontrol show job -o "$d_job" | grep -o 'RunTime=[0-9:]*' | cut -d= -f2)
elapsed "(d) passed: job $d_job stopped by --signal=B:TERM@20 after $d_run, before its limit"

rm -rf "$WORK"
elapsed "done"
