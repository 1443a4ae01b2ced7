#!/usr/bin/env bash
# Two socnav binaries measured in alternation on this machine, as issue 27's targets are
# stated: `bench learner` (rays, batch 256) at 1 and 2 threads, and `bench train` of the tuned
# preset under /usr/bin/time (cores busy = CPU seconds / wall seconds). One JSON line per
# measurement is appended to experiments/bench/results.jsonl, tagged with the binary's version.
#   bash experiments/bench/side_by_side.sh OLD_SOCNAV NEW_SOCNAV [ROUNDS] [learner|train|all]
# Run it on a quiet machine.
set -euo pipefail
cd "$(dirname "$0")/../.."
export OPENBLAS_NUM_THREADS=1
old=$1 new=$2 rounds=${3:-3} what=${4:-all}
out=experiments/bench/results.jsonl
machine="$(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"

record() {  # record <binary> <time file> <args...>: one tagged JSON line
  local bin=$1 timefile=$2
  shift 2
  local line
  line=$(/usr/bin/time -f "%U %S %e" -o "$timefile" "$bin" "$@")
  /usr/bin/python3 - "$line" "$("$bin" --version | cut -d' ' -f2)" "$machine" "socnav $*" \
    "$(cut -d' ' -f1 /proc/loadavg)" "$(cat "$timefile")" >>"$out" <<'PY'
import json, sys, datetime
j = json.loads(sys.argv[1])
user, sys_s, wall = map(float, sys.argv[6].split())
j.update(commit=sys.argv[2], machine=sys.argv[3], command=sys.argv[4], date=datetime.date.today().isoformat(),
         loadavg_1min_after=float(sys.argv[5]), cores_busy=round((user + sys_s) / wall, 3),
         note="issue 27: side_by_side.sh, old and new binaries alternated")
print(json.dumps(j, sort_keys=True))
PY
  tail -n1 "$out" | /usr/bin/python3 -c "import json,sys; j=json.loads(sys.stdin.read()); \
print(j['commit'], j['bench'], j.get('torch_threads', ''), 'updates/s %.1f' % j['updates_per_s'], \
'samples/s %.0f' % j.get('samples_per_s', 0), 'gflops %.1f / gemm %.1f' % (j.get('gflops', 0), j.get('gemm_gflops', 0)), \
'cores %.2f' % j['cores_busy'])"
}

t=$(mktemp)
for ((r = 1; r <= rounds; ++r)); do
  if [[ $what == learner || $what == all ]]; then
    for bin in "$old" "$new"; do
      for threads in 1 2; do
        record "$bin" "$t" bench learner --encoder rays --batch 256 --threads $threads --json \
          --seconds 8 --fill 3000
      done
    done
  fi
  if [[ $what == train || $what == all ]]; then
    for bin in "$old" "$new"; do
      record "$bin" "$t" bench train configs/train/rrl_memory_tuned.yaml --seconds 40 --json
    done
  fi
done
rm -f "$t"
