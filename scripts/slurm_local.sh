#!/usr/bin/env bash
# A real one-node Slurm cluster on this machine, for testing `irgail experiment --executor slurm`.
#   scripts/slurm_local.sh start   installs slurm-wlm and munge (Debian) if missing, starts munged,
#                                  slurmctld and slurmd; prints `export SLURM_CONF=...`
#   scripts/slurm_local.sh stop    stops the three daemons
#   scripts/slurm_local.sh env     prints the export line
# Needs root (no systemd needed). State, logs and the config live in $IRGAIL_SLURM_DIR
# (default /tmp/irgail-slurm). See shared/reference/slurm_local.md for why each setting is there.
set -euo pipefail
DIR="${IRGAIL_SLURM_DIR:-/tmp/irgail-slurm}"
CONF="$DIR/slurm.conf"

install() {
    if command -v slurmctld >/dev/null && command -v munged >/dev/null && command -v sbatch >/dev/null; then
        return
    fi
    echo "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq slurm-wlm munge >/dev/null
}

start_munge() {
    mkdir -p /etc/munge /run/munge /var/log/munge /var/lib/munge
    if [[ ! -s /etc/munge/munge.key ]]; then
        head -c 1024 /dev/urandom > /etc/munge/munge.key
    fi
    chown -R munge:munge /etc/munge /run/munge /var/log/munge /var/lib/munge
    chmod 0400 /etc/munge/munge.key
    if ! pgrep -x munged >/dev/null; then
        munged --force 2>/dev/null || munged --force
    fi
}

write_conf() {
    mkdir -p "$DIR/spool" "$DIR/state" "$DIR/log"
    local cpus mem
    cpus=$(nproc)
    # RealMemory must not exceed what slurmd detects.
    mem=$(slurmd -C 2>/dev/null | tr ' ' '\n' | sed -n 's/^RealMemory=//p' | head -1)
    mem=${mem:-1000}
    cat > "$CONF" <<CONF
ClusterName=irgail
SlurmctldHost=localhost
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmdSpoolDir=$DIR/spool
StateSaveLocation=$DIR/state
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
NodeName=localhost CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=main Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
}

case "${1:-}" in
start)
    install
    start_munge
    write_conf
    export SLURM_CONF="$CONF"
    if [[ -f "$DIR/slurmctld.pid" ]] && kill -0 "$(cat "$DIR/slurmctld.pid")" 2>/dev/null; then
        echo "slurmctld already running"
    else
        slurmctld -f "$CONF"
    fi
    if [[ -f "$DIR/slurmd.pid" ]] && kill -0 "$(cat "$DIR/slurmd.pid")" 2>/dev/null; then
        echo "slurmd already running"
    else
        slurmd -f "$CONF"
    fi
    for _ in $(seq 60); do
        if sinfo -h -o '%t' 2>/dev/null | grep -q idle; then
            echo "Slurm is up: $(sinfo -h -o '%P %D %t %c CPUs')"
            echo "export SLURM_CONF=$CONF"
            exit 0
        fi
        sleep 1
    done
    echo "the node did not become idle within 60 s; logs in $DIR/log" >&2
    exit 1
    ;;
stop)
    for f in slurmd slurmctld; do
        if [[ -f "$DIR/$f.pid" ]]; then kill "$(cat "$DIR/$f.pid")" 2>/dev/null || true; fi
    done
    pkill -x munged 2>/dev/null || true
    echo "stopped"
    ;;
env)
    echo "export SLURM_CONF=$CONF"
    ;;
*)
    echo "usage: $0 start|stop|env" >&2
    exit 2
    ;;
esac
