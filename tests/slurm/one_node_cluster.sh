#!/bin/bash
# A one-node Slurm cluster on this machine for the tests (docs/cluster.md): munged, slurmctld
# and slurmd from Debian's packages, everything (key, config, state, spool, logs, sockets) in
# one folder, the daemons talking over 127.0.0.1 only. Run it inside a private network
# namespace (tests/transport/netns_run.sh) so nothing can leave the machine.
#
#   one_node_cluster.sh start DIR   writes DIR/slurm.conf, starts the daemons, waits for the node
#   one_node_cluster.sh stop DIR    stops them (and prints their logs' errors if asked: VERBOSE=1)
#
# Slurm binds its ports with getaddrinfo(AI_ADDRCONFIG), which finds no IPv4 address on a
# namespace whose only address is 127.0.0.1; a second loopback address (127.0.0.2) on lo
# satisfies it without giving the namespace any route off the machine. Done here when the
# namespace is private (run as root inside netns_run.sh).
#
# Clients find the cluster with SLURM_CONF=DIR/slurm.conf.
set -euo pipefail
cmd=${1:?usage: $0 start|stop DIR}
dir=${2:?usage: $0 start|stop DIR}
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)

stop() {
  for d in slurmd slurmctld munged; do
    if [ -f "$dir/$d.pid" ]; then
      pid=$(cat "$dir/$d.pid")
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$pid" 2>/dev/null || true
      rm -f "$dir/$d.pid"
    fi
  done
}

fail() {
  echo "one_node_cluster: $*" >&2
  for f in munged.log slurmctld.log slurmd.log; do
    [ -f "$dir/$f" ] && { echo "--- $dir/$f (last lines)" >&2; tail -n 15 "$dir/$f" >&2; }
  done
  stop
  exit 1
}

if [ "$cmd" = stop ]; then stop; exit 0; fi
[ "$cmd" = start ] || { echo "usage: $0 start|stop DIR" >&2; exit 2; }

if ! ip -4 addr show dev lo | grep -q '127.0.0.2'; then
  ip addr add 127.0.0.2/32 dev lo 2>/dev/null || true
fi

user=$(id -un)
host=$(hostname -s)
mkdir -p "$dir/munge" "$dir/state" "$dir/spool"
chmod 0755 "$dir/munge"

# munge: a fresh key for this cluster, its own socket.
rm -f "$dir/munge/munge.key"
mungekey --create --keyfile="$dir/munge/munge.key" >/dev/null 2>&1 || fail "mungekey could not create a key"
chmod 0600 "$dir/munge/munge.key"
munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
  --pid-file="$dir/munged.pid" --log-file="$dir/munged.log" --seed-file="$dir/munge/munged.seed" \
  || fail "munged did not start"

# Memory the node offers: 80 % of this machine's (slurmd refuses a node that claims more).
mem_mb=$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.8 }' /proc/meminfo)
cpus=$(nproc)
cat > "$dir/slurm.conf" <<CONF
# Written by tests/slurm/one_node_cluster.sh: a one-node test cluster on 127.0.0.1.
ClusterName=cfn-test
SlurmctldHost=$host(127.0.0.1)
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
SlurmctldPort=${SLURMCTLD_PORT:-16817}
SlurmdPort=${SLURMD_PORT:-16818}
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$dir/slurm.conf"

slurmctld -f "$dir/slurm.conf" || fail "slurmctld did not start"
slurmd -f "$dir/slurm.conf" || fail "slurmd did not start"

# Wait for the node to be idle (at most 60 s).
for _ in $(seq 120); do
  state=$(sinfo -h -N -o '%T' 2>/dev/null | head -n 1 || true)
  [ "$state" = idle ] && exit 0
  sleep 0.5
done
fail "the node did not become idle (state: '${state:-none}')"
