#!/bin/sh
# slurm_cluster.sh start DIR | stop DIR: a Slurm cluster of this machine alone, for the tests
# (root; Debian's slurm-wlm and munge, which tools/setup.sh installs).  Everything lives in DIR:
# its own munge key and socket, a generated slurm.conf (this host as controller and only node,
# CPUs = nproc, one partition "test", ports of its own), state, spool and logs.  The daemons
# run in the foreground under this script's shell; their pids are in DIR/*.pid and `stop`
# ends them by pid.  `start` exits 0 when the node is idle, 1 (with the logs' tails) if not.
# Use it with SLURM_CONF=DIR/slurm.conf for sbatch, squeue, scancel.
set -u
cmd=$1
D=$2
if [ "$cmd" = stop ]; then
    for p in slurmd slurmctld munged; do
        [ -f "$D/$p.pid" ] && kill "$(cat "$D/$p.pid")" 2>/dev/null
    done
    for i in $(seq 1 50); do
        alive=0
        for p in slurmd slurmctld munged; do
            [ -f "$D/$p.pid" ] && kill -0 "$(cat "$D/$p.pid")" 2>/dev/null && alive=1
        done
        [ $alive = 0 ] && break
        sleep 0.1
    done
    for p in slurmd slurmctld munged; do
        [ -f "$D/$p.pid" ] && kill -9 "$(cat "$D/$p.pid")" 2>/dev/null
    done
    exit 0
fi
mkdir -p "$D/munge" "$D/state" "$D/spool" "$D/log"
chmod 700 "$D/munge"
# a key of its own (munged refuses a key others can read)
dd if=/dev/urandom of="$D/munge/key" bs=1024 count=1 2>/dev/null
chmod 600 "$D/munge/key"
H=$(hostname -s)
N=$(nproc)
# ports of our own, away from a system Slurm's 6817/6818
P=$((20000 + $$ % 20000))
cat >"$D/slurm.conf" <<CONF
ClusterName=bhltest
SlurmctldHost=$H
SlurmctldPort=$P
SlurmdPort=$((P + 1))
AuthType=auth/munge
AuthInfo=socket=$D/munge/sock
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.daemon.pid
SlurmdPidFile=$D/slurmd.daemon.pid
SlurmctldLogFile=$D/log/slurmctld.log
SlurmdLogFile=$D/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
KillWait=5
MinJobAge=60
NodeName=$H CPUs=$N State=UNKNOWN
PartitionName=test Nodes=$H Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$D/slurm.conf"
munged --foreground --force --socket="$D/munge/sock" --key-file="$D/munge/key" \
    --log-file="$D/log/munged.log" --pid-file="$D/munge/pid" --seed-file="$D/munge/seed" \
    >/dev/null 2>&1 &
echo $! >"$D/munged.pid"
for i in $(seq 1 50); do [ -S "$D/munge/sock" ] && break; sleep 0.1; done
slurmctld -D >"$D/log/slurmctld.out" 2>&1 &
echo $! >"$D/slurmctld.pid"
sleep 0.5
slurmd -D >"$D/log/slurmd.out" 2>&1 &
echo $! >"$D/slurmd.pid"
for i in $(seq 1 100); do
    st=$(sinfo -h -o %t 2>/dev/null)
    [ "$st" = idle ] && exit 0
    sleep 0.2
done
echo "slurm did not start (node state \"$st\"):" >&2
tail -5 "$D/log/munged.log" "$D/log/slurmctld.log" "$D/log/slurmd.log" "$D/log/"*.out >&2 2>/dev/null
exit 1
