#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, for the tests: munge, slurmctld and slurmd on
# localhost with their state, logs and configuration in DIR (nothing outside DIR is written but
# munge's socket). Debian's slurm-wlm 22.05 and munge (`apt-get install -y slurm-wlm munge`);
# run as root (slurmd starts jobs as their user).
#
#   bash examples/slurm/local-cluster.sh start DIR   # then: export SLURM_CONF=DIR/slurm.conf
#   bash examples/slurm/local-cluster.sh stop DIR
set -euo pipefail
cmd=${1:?start or stop}
dir=$(mkdir -p "${2:?DIR}" && cd "$2" && pwd)
conf="$dir/slurm.conf"
export SLURM_CONF="$conf"
case "$cmd" in
start)
  host=$(hostname -s)
  # nproc --all: not lowered by OMP_NUM_THREADS or an affinity mask (a test runner may set them).
  cpus=$(nproc --all)
  mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2 ))
  mkdir -p "$dir/ctld" "$dir/slurmd" "$dir/munge"
  cat > "$conf" <<CONF
ClusterName=hyperstat-test
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/backfill
# A test cluster: schedule every second or two (dependent jobs start soon after their array).
SchedulerParameters=sched_interval=2,bf_interval=2
MinJobAge=600
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
StateSaveLocation=$dir/ctld
SlurmdSpoolDir=$dir/slurmd
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  # munge: its own socket, log and pid in DIR (a munged already serving the default socket is
  # left alone); the key is the package's (/etc/munge/munge.key).
  munged --force --socket="$dir/munge/munge.socket" --pid-file="$dir/munge/munged.pid" \
    --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/munged.seed"
  slurmctld
  slurmd
  # The node is up when sinfo says idle (a few seconds).
  for _ in $(seq 60); do
    if sinfo -h -o %t 2>/dev/null | grep -q idle; then
      echo "slurm: node $host idle ($cpus CPUs), SLURM_CONF=$conf"
      exit 0
    fi
    sleep 0.5
  done
  echo "slurm: the node did not come up; logs:" >&2
  tail -n 20 "$dir/slurmctld.log" "$dir/slurmd.log" "$dir/munge/munged.log" >&2 || true
  exit 1
  ;;
stop)
  for pidfile in "$dir/slurmd.pid" "$dir/slurmctld.pid" "$dir/munge/munged.pid"; do
    if [ -s "$pidfile" ]; then
      pid=$(cat "$pidfile")
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 40); do kill -0 "$pid" 2>/dev/null || break; sleep 0.25; done
    fi
  done
  ;;
*)
  echo "usage: $0 start|stop DIR" >&2
  exit 2
  ;;
esac
