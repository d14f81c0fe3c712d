#!/usr/bin/env bash
# A single-node SLURM (Debian 12, slurm-wlm 22.05 + munge) for the SLURM sweep test, after the
# workplace's tested recipe (../shared/slurm-single-node.md). Needs root. State, spool, logs
# and the config live under $SLURM_CI_DIR (default /tmp/slurm-ci); clients need
# SLURM_CONF=$SLURM_CI_DIR/slurm.conf.
#   bash scripts/slurm-single-node.sh          start, run a 2-task array smoke test, stop
#   KEEP_RUNNING=1 bash scripts/slurm-single-node.sh   leave the daemons up; stop them with
#   bash scripts/slurm-single-node.sh stop     (kills exactly the PIDs this script started)
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
S=${SLURM_CI_DIR:-/tmp/slurm-ci}
export SLURM_CONF=$S/slurm.conf

stop() {  # only the daemons this script started, by PID, and wait for them
  local pids
  pids="$(cat "$S/slurmd.bgpid" "$S/ctld.bgpid" 2>/dev/null || true)"
  [ -f "$S/munge.started" ] && pids="$pids $(cat /run/munge/munged.pid 2>/dev/null || true)"
  for p in $pids; do kill "$p" 2>/dev/null || true; done
  for _ in $(seq 40); do
    alive=0
    for p in $pids; do kill -0 "$p" 2>/dev/null && alive=1; done
    [ $alive = 0 ] && break
    sleep 0.25
  done
  rm -f "$S/slurmd.bgpid" "$S/ctld.bgpid" "$S/munge.started"
}
if [ "${1:-}" = stop ]; then stop; exit 0; fi

dpkg -s slurm-wlm munge >/dev/null 2>&1 || apt-get install -y -qq --no-install-recommends slurm-wlm munge
NCPU=$(nproc)
rm -rf "$S"; mkdir -p "$S"/{state,spool,log,out}; chmod 1777 "$S/out"

# munge: the package's postinst normally creates the key; create it if absent.
[ -s /etc/munge/munge.key ] || mungekey --create --keyfile=/etc/munge/munge.key
chown munge:munge /etc/munge/munge.key; chmod 0400 /etc/munge/munge.key
install -d -o munge -g munge -m 0755 /run/munge /var/log/munge /var/lib/munge
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  runuser -u munge -- /usr/sbin/munged   # forks; PID in /run/munge/munged.pid
  touch "$S/munge.started"
fi
munge -n | unmunge >/dev/null

cat > "$SLURM_CONF" <<CONF
ClusterName=ci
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
JobCompType=jobcomp/filetxt
JobCompLoc=$S/log/jobcomp.txt
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
MailProg=/bin/true
StateSaveLocation=$S/state
SlurmdSpoolDir=$S/spool
SlurmctldPidFile=$S/slurmctld.pid
SlurmdPidFile=$S/slurmd.pid
SlurmctldLogFile=$S/log/slurmctld.log
SlurmdLogFile=$S/log/slurmd.log
SlurmctldPort=${SLURMCTLD_PORT:-6817}
SlurmdPort=${SLURMD_PORT:-6818}
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$NCPU State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF

[ "${KEEP_RUNNING:-0}" = 1 ] || trap stop EXIT
trap 'stop; exit 1' ERR

/usr/sbin/slurmctld -D -i >"$S/log/slurmctld.stdout" 2>&1 & echo $! >"$S/ctld.bgpid"
for _ in $(seq 60); do scontrol ping 2>/dev/null | grep -q UP && break; sleep 0.5; done
scontrol ping | grep -q UP || { echo "slurmctld did not come up"; cat "$S"/log/slurmctld.*; exit 1; }
/usr/sbin/slurmd -D -N localhost >"$S/log/slurmd.stdout" 2>&1 & echo $! >"$S/slurmd.bgpid"
for _ in $(seq 60); do sinfo -h -o %t 2>/dev/null | grep -qx idle && break; sleep 0.5; done
sinfo -h -o %t | grep -qx idle || { echo "node not idle"; sinfo; cat "$S"/log/slurmd.*; exit 1; }

# Smoke test: a 2-task array; sbatch --wait fails if a task fails.
sbatch --wait --chdir="$S/out" --array=0-1 --output="$S/out/arr_%A_%a.out" \
       --wrap 'echo $SLURM_ARRAY_TASK_ID' >/dev/null
test "$(cat "$S"/out/arr_*_*.out | sort -n | tr '\n' ' ')" = "0 1 "
echo "slurm single-node: up (SLURM_CONF=$SLURM_CONF)"
