#!/usr/bin/env bash
# Starts a single-node Slurm (slurmctld + slurmd, munge for authentication) for the Slurm
# integration test, everything under one temporary folder: configuration, munge key and
# socket, state, spool, logs and the pid of every daemon it started (slurm-down.sh stops
# exactly those). Installs Debian's slurm-wlm and munge first when they are missing.
# Prints the SLURM_CONF to export; safe to run again (an already running cluster is kept).
set -euo pipefail

DIR="${DVTI_SLURM_DIR:-/tmp/dvti-slurm}"
export SLURM_CONF="$DIR/slurm.conf"

if ! command -v slurmctld >/dev/null 2>&1 || ! command -v munged >/dev/null 2>&1; then
  echo "slurm-up: installing slurm-wlm and munge" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq slurm-wlm munge >/dev/null
fi

alive() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }
if alive "$DIR/pids/slurmctld.pid" && alive "$DIR/pids/slurmd.pid" && alive "$DIR/pids/munged.pid"; then
  echo "slurm-up: already running in $DIR" >&2
  echo "export SLURM_CONF=$SLURM_CONF"
  exit 0
fi

mkdir -p "$DIR"/{munge,state,spool,log,pids}
chmod 700 "$DIR/munge"
HOST="$(hostname -s)"
CPUS="$(nproc)"
MEM_MIB="$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 * 9 / 10 ))"

[ -f "$DIR/munge/munge.key" ] || mungekey -c -f -k "$DIR/munge/munge.key"
chmod 400 "$DIR/munge/munge.key"
munged -F -f --key-file="$DIR/munge/munge.key" --socket="$DIR/munge/munge.socket.2" \
  --pid-file="$DIR/munge/munged.pid" --log-file="$DIR/log/munged.log" \
  --seed-file="$DIR/munge/munged.seed" >/dev/null 2>&1 &
echo $! > "$DIR/pids/munged.pid"
for _ in $(seq 50); do [ -S "$DIR/munge/munge.socket.2" ] && break; sleep 0.1; done

cat > "$SLURM_CONF" <<CONF
ClusterName=dvti
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
AuthInfo=socket=$DIR/munge/munge.socket.2
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
NodeName=$HOST CPUs=$CPUS RealMemory=$MEM_MIB State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF

slurmctld -D -f "$SLURM_CONF" >"$DIR/log/slurmctld.out" 2>&1 &
echo $! > "$DIR/pids/slurmctld.pid"
slurmd -D -f "$SLURM_CONF" >"$DIR/log/slurmd.out" 2>&1 &
echo $! > "$DIR/pids/slurmd.pid"

for _ in $(seq 120); do
  state="$(sinfo -h -o %T 2>/dev/null || true)"
  case "$state" in idle*|mix*|alloc*) break ;; esac
  sleep 0.5
done
case "$(sinfo -h -o %T 2>/dev/null || true)" in
  idle*|mix*|alloc*) echo "slurm-up: node $HOST ($CPUS CPUs, $MEM_MIB MiB) is up; state in $DIR" >&2 ;;
  *)
    echo "slurm-up: the node did not come up; logs in $DIR/log" >&2
    tail -n 20 "$DIR/log/slurmctld.log" "$DIR/log/slurmd.log" >&2 || true
    exit 1
    ;;
esac
echo "export SLURM_CONF=$SLURM_CONF"
