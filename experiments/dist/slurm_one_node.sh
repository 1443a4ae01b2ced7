#!/usr/bin/env bash
# A one-node Slurm on this machine (Debian's munge, slurmctld and slurmd; a minimal slurm.conf
# in a temporary folder), then experiments/slurm/train.sbatch with 2 tasks to completion: the
# real-Slurm check of issue 18 (tests/dist/slurm_slow_test.cc runs it; needs root).
#   experiments/dist/slurm_one_node.sh SOCNAV_BINARY OUT_DIR [key=value ...]
# Prints the job's output; exit 0 when the job completed and rank 0 reported 2 ranks (slurm).
set -euo pipefail
socnav="$(realpath "${1:?usage: slurm_one_node.sh SOCNAV OUT_DIR [key=value ...]}")"
out="$(realpath -m "${2:?usage: slurm_one_node.sh SOCNAV OUT_DIR [key=value ...]}")"
shift 2
repo="$(cd "$(dirname "$0")/../.." && pwd)"
tmp="$(mktemp -d /tmp/socnav-slurm.XXXXXX)"
host="$(hostname -s)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT

# munge: its own socket and key folder, so a system munged (if any) is left alone.
chmod 755 "$tmp"
mkdir -p "$tmp/munge" "$tmp/state" "$tmp/spool"
chown munge:munge "$tmp/munge" 2>/dev/null || true
runuser -u munge -- munged --socket="$tmp/munge/munge.socket" --pid-file="$tmp/munge/munged.pid" \
  --log-file="$tmp/munge/munged.log" --seed-file="$tmp/munge/seed" --force
pids+=("$(cat "$tmp/munge/munged.pid")")

port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
cat >"$tmp/slurm.conf" <<CONF
ClusterName=socnavtest
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$tmp/munge/munge.socket,cred_expire=10
CredType=cred/munge
SlurmctldPort=$(port)
SlurmdPort=$(port)
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP OverSubscribe=YES
CONF
export SLURM_CONF="$tmp/slurm.conf"
slurmctld -D -i -f "$SLURM_CONF" >"$tmp/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" -N "$host" >"$tmp/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 100); do
  sinfo -h -o %T 2>/dev/null | grep -qE "idle|mixed" && break
  sleep 0.2
done
sinfo || { cat "$tmp"/*.log "$tmp"/*.out >&2; exit 1; }

cd "$tmp"
job=$(SOCNAV="$socnav" sbatch --parsable --ntasks=2 --ntasks-per-node=2 --cpus-per-task=1 \
  --output="$tmp/job.out" "$repo/experiments/slurm/train.sbatch" \
  "$repo/configs/train/quick.yaml" "$out" "$@")
echo "slurm_one_node: job $job submitted" >&2
# REQUEUE=1: once the run has logged, the preemption warning (SIGUSR1 to the batch script), so
# that the job checkpoints, requeues itself and resumes to completion.
if [ "${REQUEUE:-0}" = 1 ]; then
  for _ in $(seq 600); do [ -s "$out/metrics.jsonl" ] && break; sleep 0.2; done
  scancel --signal=USR1 --batch "$job"
  echo "slurm_one_node: sent SIGUSR1 to job $job" >&2
  # Slurm holds a requeued job back until the old credential expires: cred_expire (120 s by
  # default, 10 s in this slurm.conf; starting it earlier fails with "credential revoked").
fi
for _ in $(seq 600); do
  state=$(scontrol show job "$job" 2>/dev/null | grep -oE "JobState=[A-Z_]+" | cut -d= -f2)
  case "$state" in COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY) break ;; esac
  sleep 0.5
done
cat "$tmp/job.out"
echo "slurm_one_node: job $job $state, $(scontrol show job "$job" | grep -oE "Restarts=[0-9]+")" >&2
[ "$state" = COMPLETED ] && grep -q "2 ranks (slurm)" "$tmp/job.out"
