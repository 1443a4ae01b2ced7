#!/usr/bin/env bash
# What generated layouts cost collection (issue 28: a mixed scene set must run at >= 0.8 of the
# iGibson rate): `bench env` on the iGibson training houses, on general.yaml's 407 fixed layouts
# and on general-unlimited.yaml (a new layout every episode that draws a generator), alternated
# ROUNDS times at 1 and 2 threads. With `train` as third argument, also `bench train` of
# general_close.yaml on the iGibson houses and on the unlimited set, alternated ROUNDS times: the
# rate a training run collects at. Each measurement is a line of experiments/bench/results.jsonl
# (with the commit and the load average); the rates go to stdout.
#
#   bash experiments/bench/layout_cost.sh [SOCNAV] [ROUNDS] [train]
set -euo pipefail
cd "$(dirname "$0")/../.."
socnav="${1:-build/apps/socnav/socnav}" rounds="${2:-3}" train="${3:-}"
export OPENBLAS_NUM_THREADS=1
commit=$("$socnav" --version 2>&1 | awk '{print $2}' || true)

# Runs `socnav ARGS... --json`, appends its line to results.jsonl and prints the rates.
measure() {
  local line
  line=$("$socnav" "$@" --json | tail -n 1)
  /usr/bin/python3 - "$line" "socnav $* --json" "$commit" <<'PY'
import json, os, sys
d = json.loads(sys.argv[1])
d.update(command=sys.argv[2], commit=sys.argv[3], date=os.popen("date +%F").read().strip(),
         machine="2 cores, AMD EPYC", load="loadavg %s" % open("/proc/loadavg").read().split()[0])
with open("experiments/bench/results.jsonl", "a") as f:
    f.write(json.dumps(d, sort_keys=True) + "\n")
print(d["bench"], d.get("threads", ""), d.get("maps") or d.get("scenes"),
      round(d["env_steps_per_s"]), "env steps/s;", "updates/s", round(d.get("updates_per_s", 0), 1),
      "layouts built ahead", d.get("layouts_prefetched"), "at reset", d.get("layouts_built_at_reset"))
PY
}

for ((r = 0; r < rounds; ++r)); do
  for threads in 1 2; do
    for scenes in igibson configs/scenes/general.yaml configs/scenes/general-unlimited.yaml; do
      measure bench env --envs 64 --threads "$threads" --peds 5 --steps 2000 --scenes "$scenes"
    done
  done
done
[ "$train" = train ] || exit 0
for ((r = 0; r < rounds; ++r)); do
  for scenes in igibson configs/scenes/general-unlimited.yaml; do
    measure bench train configs/train/general_close.yaml --seconds 60 --scenes "$scenes"
  done
done
