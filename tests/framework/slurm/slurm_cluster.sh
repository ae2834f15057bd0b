#!/usr/bin/env bash
# A real single-node Slurm cluster on localhost for tests (shared/reference/SLURM.md):
#   slurm_cluster.sh start DIR   -> writes DIR/env (source it: SLURM_CONF) and starts the daemons
#   slurm_cluster.sh stop DIR    -> cancels jobs and stops the daemons it started
set -euo pipefail
cmd=$1
dir=$(realpath -m "$2")
case "$cmd" in
start)
  mkdir -p "$dir"/{state,spool,log}
  cpus=$(slurmd -C | sed -n 's/.*CPUs=\([0-9]*\).*/\1/p')
  sockets=$(slurmd -C | sed -n "s/.*SocketsPerBoard=\([0-9]*\).*/\1/p")
  cores=$(slurmd -C | sed -n 's/.*CoresPerSocket=\([0-9]*\).*/\1/p')
  threads=$(slurmd -C | sed -n 's/.*ThreadsPerCore=\([0-9]*\).*/\1/p')
  cat > "$dir/slurm.conf" <<CONF
ClusterName=priorlab-test
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MailProg=/bin/true
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0
ReturnToService=2
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus Sockets=$sockets CoresPerSocket=$cores ThreadsPerCore=$threads RealMemory=2000 State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF=$dir/slurm.conf
  echo "export SLURM_CONF=$dir/slurm.conf" > "$dir/env"
  # munge: one key for the machine; a daemon of our own unless one already answers.
  if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    [ -f /etc/munge/munge.key ] || mungekey --create --force --keyfile /etc/munge/munge.key
    chown munge:munge /etc/munge/munge.key; chmod 0400 /etc/munge/munge.key
    mkdir -p /run/munge /var/log/munge /var/lib/munge; chown munge:munge /run/munge /var/log/munge /var/lib/munge
    setpriv --reuid=munge --regid=munge --init-groups /usr/sbin/munged -F >"$dir/log/munged.log" 2>&1 &
    echo $! > "$dir/munged.pid"
    for _ in $(seq 100); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
  fi
  slurmctld -D -c -i >"$dir/log/slurmctld.out" 2>&1 &
  echo $! > "$dir/slurmctld.daemon"
  for _ in $(seq 100); do scontrol ping 2>/dev/null | grep -q UP && break; sleep 0.1; done
  slurmd -D -N localhost >"$dir/log/slurmd.out" 2>&1 &
  echo $! > "$dir/slurmd.daemon"
  for _ in $(seq 200); do [ "$(sinfo -h -o %t 2>/dev/null)" = idle ] && break; sleep 0.1; done
  [ "$(sinfo -h -o %t)" = idle ] || { echo "slurm did not come up"; cat "$dir"/log/*; exit 1; }
  ;;
stop)
  export SLURM_CONF=$dir/slurm.conf
  scancel --user=root 2>/dev/null || true
  for _ in $(seq 100); do [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 0.1; done
  for f in slurmd.daemon slurmctld.daemon munged.pid; do
    [ -f "$dir/$f" ] || continue
    pid=$(cat "$dir/$f")
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
  ;;
esac
