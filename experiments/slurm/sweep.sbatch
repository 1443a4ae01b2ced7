#!/bin/bash
# Workers of one `socnav sweep` study as a Slurm job array (apps/sweep/README.md, "Many
# machines"). Every array task runs the same command against the same PostgreSQL study: each asks
# the study for its next trial until the study has its total, so the array's size only says how
# many trials run at once (and %N how many tasks Slurm starts at a time).
#
#   echo 'postgresql://USER:PASSWORD@dbhost/sweeps' > ~/.socnav-sweep-db && chmod 600 ~/.socnav-sweep-db
#   sbatch --array=0-7%4 experiments/slurm/sweep.sbatch experiments/sweeps/rrl-lr-ratio.yaml
#
# The URL stays in that file (read by `sweep.storage=file:...`): not on the command line, not in
# the sweep folder. SWEEP_DB names another file; SWEEP_OUT the folder (default sweeps/<job id>,
# on the shared file system, so that a trial whose task was preempted or killed is resumed from
# its checkpoints by the next task that finds its lease expired; without a shared folder it is
# run again from the start). Extra arguments after the sweep file are passed on (key=value).
#SBATCH --job-name=socnav-sweep
#SBATCH --cpus-per-task=2
#SBATCH --mem=8G
#SBATCH --time=12:00:00
#SBATCH --output=slurm-%A_%a.out
#SBATCH --signal=B:TERM@120
# (--signal: SIGTERM to the batch shell two minutes before the time limit; forwarded below, the
# sweep stops its trials with checkpoints and releases them, and the next task resumes them.)
set -euo pipefail
sweep_file="${1:?usage: sbatch --array=0-N experiments/slurm/sweep.sbatch <sweep.yaml> [key=value ...]}"
shift
cd "${SLURM_SUBMIT_DIR:-.}"
db_file="${SWEEP_DB:-$HOME/.socnav-sweep-db}"
out="${SWEEP_OUT:-sweeps/${SLURM_ARRAY_JOB_ID:-${SLURM_JOB_ID:-local}}}"
socnav="${SOCNAV:-build/apps/socnav/socnav}"
export OPENBLAS_NUM_THREADS=1
echo "task ${SLURM_ARRAY_TASK_ID:-0} on $(hostname): ${SLURM_CPUS_PER_TASK:-2} threads, ${out}"
"$socnav" sweep "$sweep_file" "sweep.storage=file:${db_file}" "$@" --out "$out" \
  --threads "${SLURM_CPUS_PER_TASK:-2}" &
pid=$!
trap 'kill -TERM "$pid" 2>/dev/null' TERM INT
wait "$pid" || { status=$?; [ "$status" -ne 143 ] || wait "$pid" || status=$?; exit "$status"; }
