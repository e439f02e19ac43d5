#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, to try and test edgran's
# Slurm scripts (docs/cluster.md): the Debian packages slurmctld, slurmd,
# slurm-client and munge, a slurm.conf for this host with its cores and
# memory, a munge key, and the three daemons munged, slurmctld and slurmd
# started directly (no systemd needed, so it works in a container).
#
#   scripts/slurm-local.sh start    # install if missing, configure, start, wait for the node
#   scripts/slurm-local.sh status   # the daemons and sinfo
#   scripts/slurm-local.sh stop     # stop the three daemons
#
# Run as root on Debian or Ubuntu. `start` is idempotent: with the
# cluster up it does nothing. It writes /etc/slurm/slurm.conf (and
# refuses to replace one it did not write), /etc/munge/munge.key if
# missing, and keeps the controller's state, the node's spool, the logs
# and the pid files in $SLURM_LOCAL_DIR (default /var/spool/slurm-local).
#
# The configuration suits a container: processes tracked by their
# parents (proctrack/linuxproc), no task plugin (task/none), no cgroups,
# no accounting; cores are the consumable (select/cons_tres, CR_Core),
# so a job asks at most `nproc` CPUs. KillWait=30: a job stopped by
# scancel or at its time limit gets SIGTERM and 30 s before SIGKILL,
# time for edgran to write its summary and checkpoint.

set -euo pipefail

STATE=${SLURM_LOCAL_DIR:-/var/spool/slurm-local}
CONF=/etc/slurm/slurm.conf
MARK="# written by edgran scripts/slurm-local.sh"
HOST=$(hostname -s)

die() {
    echo "slurm-local: $*" >&2
    exit 1
}

# Installs the packages when a command is missing (one apt-get update).
install_packages() {
    local missing=()
    command -v munged >/dev/null || missing+=(munge)
    command -v slurmctld >/dev/null || missing+=(slurmctld)
    command -v slurmd >/dev/null || missing+=(slurmd)
    command -v sbatch >/dev/null || missing+=(slurm-client)
    [[ ${#missing[@]} -eq 0 ]] && return 0
    command -v apt-get >/dev/null || die "missing ${missing[*]} and no apt-get to install them"
    echo "slurm-local: installing ${missing[*]}" >&2
    # Keep the packages' scripts from starting services: they are started below.
    local policy=/usr/sbin/policy-rc.d restore=""
    if [[ ! -e $policy ]]; then
        printf '#!/bin/sh\nexit 101\n' >"$policy"
        chmod +x "$policy"
        restore=yes
    fi
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
    [[ -n $restore ]] && rm -f "$policy"
    return 0
}

# slurm.conf for this host: its cores (nproc) and memory (MemTotal), one
# partition `local` holding the node.
write_conf() {
    if [[ -e $CONF ]] && ! grep -qF "$MARK" "$CONF"; then
        die "$CONF exists and was not written by this script; not replacing it"
    fi
    local cpus mem_mb
    cpus=$(nproc)
    mem_mb=$(awk '/^MemTotal:/ { printf "%d", $2 / 1024 * 0.95 }' /proc/meminfo)
    mkdir -p /etc/slurm "$STATE/ctld" "$STATE/d"
    cat >"$CONF" <<EOF
$MARK
# A one-node cluster on $HOST for testing, reached at 127.0.0.1 (no name
# lookup needed); see the script.
ClusterName=local
SlurmctldHost=$HOST(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$STATE/ctld
SlurmdSpoolDir=$STATE/d
SlurmctldPidFile=$STATE/slurmctld.pid
SlurmdPidFile=$STATE/slurmd.pid
SlurmctldLogFile=$STATE/slurmctld.log
SlurmdLogFile=$STATE/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MailProg=/bin/true
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
# The node as configured here, whatever a container's hardware report says.
SlurmdParameters=config_overrides
ReturnToService=2
KillWait=30
MinJobAge=600
InactiveLimit=0
SlurmdTimeout=300
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=local Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
}

# A munge key, when there is none.
ensure_key() {
    local key=/etc/munge/munge.key
    [[ -s $key ]] && return 0
    mkdir -p /etc/munge
    dd if=/dev/urandom of="$key" bs=1024 count=1 status=none
    chown munge:munge "$key"
    chmod 0400 "$key"
}

# True when munge credentials round-trip through a running munged.
munge_works() {
    munge -n 2>/dev/null | unmunge >/dev/null 2>&1
}

# True when the process of pid file $1 is alive.
alive() {
    local pid
    [[ -s $1 ]] || return 1
    pid=$(<"$1")
    kill -0 "$pid" 2>/dev/null
}

# The node's state as sinfo shows it: idle, mix, alloc, down, drain, ...
node_state() {
    sinfo -h -N -n "$HOST" -o %t 2>/dev/null | head -n 1
}

# Waits up to $1 seconds until the node reports a usable state.
wait_idle() {
    local state="" i
    for ((i = 0; i < $1 * 2; i++)); do
        state=$(node_state)
        case $state in
        idle | mix | alloc) return 0 ;;
        esac
        sleep 0.5
    done
    die "node $HOST is '${state:-not reported}' after $1 s; see $STATE/slurmctld.log and $STATE/slurmd.log"
}

start() {
    [[ $(id -u) -eq 0 ]] || die "start needs root"
    if alive "$STATE/slurmctld.pid" && alive "$STATE/slurmd.pid" && munge_works; then
        wait_idle 30
        echo "slurm-local: already up ($(node_state) node $HOST)" >&2
        return 0
    fi
    install_packages
    write_conf
    ensure_key
    if ! munge_works; then
        install -d -o munge -g munge -m 0755 /run/munge
        install -d -o munge -g munge -m 0700 /var/lib/munge /var/log/munge
        runuser -u munge -- munged
        for _ in $(seq 20); do munge_works && break; sleep 0.25; done
        munge_works || die "munged does not answer; see /var/log/munge/munged.log"
    fi
    alive "$STATE/slurmctld.pid" || slurmctld
    for _ in $(seq 40); do scontrol ping >/dev/null 2>&1 && break; sleep 0.25; done
    alive "$STATE/slurmd.pid" || slurmd
    wait_idle 60
    echo "slurm-local: up: node $HOST, $(nproc) CPUs, partition local" >&2
}

# Stops a daemon by its pid file, waiting up to 10 s for it to go.
stop_daemon() {
    local pid
    alive "$1" || return 0
    pid=$(<"$1")
    kill "$pid"
    for _ in $(seq 40); do kill -0 "$pid" 2>/dev/null || return 0; sleep 0.25; done
    kill -KILL "$pid" 2>/dev/null || true
}

stop() {
    stop_daemon "$STATE/slurmd.pid"
    stop_daemon "$STATE/slurmctld.pid"
    stop_daemon /run/munge/munged.pid
    echo "slurm-local: stopped" >&2
}

status() {
    local d
    for d in slurmctld slurmd; do
        if alive "$STATE/$d.pid"; then echo "$d: running (pid $(<"$STATE/$d.pid"))"; else echo "$d: stopped"; fi
    done
    if munge_works; then echo "munged: running"; else echo "munged: stopped"; fi
    if alive "$STATE/slurmctld.pid"; then sinfo; fi
}

case ${1:-} in
start) start ;;
stop) stop ;;
status) status ;;
*)
    echo "usage: $0 start|stop|status" >&2
    exit 2
    ;;
esac
