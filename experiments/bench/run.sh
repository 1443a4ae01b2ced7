#!/usr/bin/env bash
# Runs the engine's benchmarks and appends one JSON line per measurement to
# experiments/bench/results.jsonl, each tagged with the commit, the machine and the command.
#   bash experiments/bench/run.sh [plan|env|dwa|learner|train|kernels|all]
# Run it on a quiet machine: other processes on the 2 cores distort every figure.
set -euo pipefail
cd "$(dirname "$0")/../.."
export OPENBLAS_NUM_THREADS=1
bin=build/apps/socnav/socnav
out=experiments/bench/results.jsonl
commit=$(git rev-parse --short HEAD)$(git diff --quiet HEAD -- . ':!experiments' || echo "+dirty")
machine="$(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
what="${1:-all}"

record() {  # record <command...>: runs it, tags its JSON line
  local line
  line=$("$@")
  /usr/bin/python3 - "$line" "$commit" "$machine" "$*" "$(cut -d' ' -f1 /proc/loadavg)" >>"$out" <<'PY'
import json, sys, datetime
j = json.loads(sys.argv[1])
j.update(commit=sys.argv[2], machine=sys.argv[3], command=sys.argv[4].replace("build/apps/socnav/socnav", "socnav"),
         date=datetime.date.today().isoformat(), loadavg_1min_after=float(sys.argv[5]))
print(json.dumps(j, sort_keys=True))
PY
  tail -n1 "$out"
}

if [[ $what == plan || $what == all ]]; then
  record $bin bench plan --json --plans 5000
  record $bin bench plan --json --plans 2000 --maps proc
  record $bin bench plan --json --plans 2000 --planner ppp --peds 5
fi
if [[ $what == env || $what == all ]]; then
  for peds in 5 10; do
    for threads in 1 2; do
      record $bin bench env --envs 64 --threads $threads --peds $peds --steps 2000 --maps train --json
    done
    record $bin bench env --envs 64 --threads 2 --peds $peds --steps 2000 --maps proc --json
  done
  record $bin bench env --envs 64 --threads 2 --peds 5 --steps 2000 --maps train --planner ppp --json
fi
if [[ $what == dwa || $what == all ]]; then
  record $bin bench dwa --json
fi
if [[ $what == learner || $what == all ]]; then
  for encoder in rays cnn; do
    record $bin bench learner --encoder $encoder --batch 256 --json
  done
fi
if [[ $what == train || $what == all ]]; then
  record $bin bench train --json --seconds 60
fi
if [[ $what == kernels || $what == all ]]; then
  build/tests/bench_kernels --benchmark_filter='Orca|Sense' --benchmark_repetitions=3 \
    --benchmark_report_aggregates_only=true 2>/dev/null | grep -E "median|Benchmark" || true
fi
