#!/bin/bash
# Data-parallel `socnav train` under Slurm (issue 18): one rank per task, N nodes x M tasks.
#   sbatch --nodes=2 --ntasks-per-node=4 --cpus-per-task=4 experiments/slurm/train.sbatch \
#       configs/train/rrl.yaml runs/rrl-dp [key=value ...]
# Each task joins as rank SLURM_PROCID; rank 0 is on the first host of SLURM_JOB_NODELIST and
# its rendezvous port is 20000 + SLURM_JOB_ID % 10000 unless MASTER_PORT is exported (the port
# must stay inside the cluster's network: c10d has no authentication).
# Preemption and the time limit: Slurm sends SIGUSR1 to this script 120 s ahead (--signal); the
# script sends SIGTERM to the ranks (rank 0 writes one checkpoint, every rank stops), requeues
# the job, and the requeued job resumes from that checkpoint (--resume when one exists).
# SOCNAV: the socnav binary (default: build/apps/socnav/socnav of the submit directory).
#SBATCH --job-name=socnav-train
#SBATCH --nodes=1
#SBATCH --ntasks-per-node=2
#SBATCH --cpus-per-task=1
#SBATCH --signal=B:USR1@120
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=socnav-train-%j.out
set -uo pipefail
config="${1:?usage: sbatch train.sbatch CONFIG OUT_DIR [key=value ...]}"
out="${2:?usage: sbatch train.sbatch CONFIG OUT_DIR [key=value ...]}"
shift 2
socnav="${SOCNAV:-${SLURM_SUBMIT_DIR:-$PWD}/build/apps/socnav/socnav}"
export OPENBLAS_NUM_THREADS=1 OMP_WAIT_POLICY=passive
resume=()
[ -e "$out/checkpoints/latest" ] && resume=(--resume)
# Every rank takes its share of the node's budget: cpus-per-task x tasks on the node.
threads=$((${SLURM_CPUS_PER_TASK:-1} * ${SLURM_NTASKS_PER_NODE:-1}))

requeue() {
  echo "train.sbatch: SIGUSR1 (preemption or time limit): checkpoint, then requeue" >&2
  # To the tasks of the job's steps, not to srun (a signalled srun kills its tasks outright).
  scancel --signal=TERM "$SLURM_JOB_ID"
  wait "$srun_pid"
  scontrol requeue "$SLURM_JOB_ID"
  exit 0
}
trap requeue USR1
srun "$socnav" train "$config" "train.threads=$threads" "$@" \
  --out "$out" "${resume[@]}" &
srun_pid=$!
wait "$srun_pid"
exit $?
