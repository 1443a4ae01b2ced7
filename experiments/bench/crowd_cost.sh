#!/usr/bin/env bash
# What groups, talking groups and waiting pedestrians cost the env step (issue 30): `bench env`
# with each model at 5 and 10 pedestrians, the plain crowd and the people crowd of
# configs/eval/table1_people.yaml alternated ROUNDS times, one thread. Each measurement is a line
# of experiments/bench/results.jsonl (with the commit and the load average); the ratios go to
# stdout.
#
#   bash experiments/bench/crowd_cost.sh [SOCNAV] [ROUNDS]
set -euo pipefail
cd "$(dirname "$0")/../.."
socnav="${1:-build/apps/socnav/socnav}" rounds="${2:-3}"
export OPENBLAS_NUM_THREADS=1
people="crowd.group_lambda=1.1 crowd.talk_share=0.5 crowd.wait_share=0.33"
commit=$("$socnav" --version 2>&1 | awk '{print $2}' || true)
for ((r = 0; r < rounds; ++r)); do
  for peds in 5 10; do
    for model in orca sfm; do
      for crowd in plain people; do
        extra=""
        [ "$crowd" = people ] && extra="$people"
        cmd="socnav bench env --envs 64 --threads 1 --peds $peds --steps 1000 --json crowd.model=$model $extra"
        # shellcheck disable=SC2086  # the overrides are words
        line=$("$socnav" bench env --envs 64 --threads 1 --peds "$peds" --steps 1000 --json \
          crowd.model="$model" $extra | tail -n 1)
        /usr/bin/python3 - "$line" "$cmd" "$commit" "$model" "$crowd" <<'PY'
import json, os, sys
d = json.loads(sys.argv[1])
d.update(command=sys.argv[2], commit=sys.argv[3], model=sys.argv[4], crowd=sys.argv[5],
         date=os.popen("date +%F").read().strip(), machine="2 cores, AMD EPYC",
         load="loadavg %s" % open("/proc/loadavg").read().split()[0])
with open("experiments/bench/results.jsonl", "a") as f:
    f.write(json.dumps(d, sort_keys=True) + "\n")
print(d["peds"], d["model"], d["crowd"], round(d["env_steps_per_s"]))
PY
      done
    done
  done
done
