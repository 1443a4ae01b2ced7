#!/usr/bin/env bash
# The robustness table of issue 30: every committed Table I policy, the general preset's and the
# classical planners, each as Table I evaluated it (same local and global planner), on the same
# episodes with pedestrians moved by the social force model (configs/eval/table1_sfm.yaml)
# instead of ORCA. The ORCA figures are the committed Table I summaries. Kept summaries
# (experiments/results/crowds/eval/<row>/summary.json) are not rerun; then table.py.
#
#   bash experiments/crowds/eval.sh [--socnav BIN] [--jobs N]
set -euo pipefail
source "$(dirname "$0")/../eval_args.sh" "$@"
res=experiments/results/crowds
mkdir -p "$res/eval"

# row, ORCA summary: Table I's rows of committed policies, the classical ones, the general
# presets with PPP.
rows=()
# Our best preset first (configs/train/general_close.yaml), then the heuristics.
for s in 0 1 2; do rows+=("close-s$s-ppp:experiments/results/general/eval/table1/close-s$s-ppp"); done
for r in dwa dwa-ppp straight straight-ppp; do rows+=("$r:experiments/results/table1/eval/$r"); done
for fam in rrl rrl-ppp rrl-astar rl-baseline memory-ppp; do
  for s in 0 1 2; do rows+=("$fam-s$s:experiments/results/table1/eval/$fam-s$s"); done
done
for s in 0 1 2; do rows+=("general-s$s-ppp:experiments/results/general/eval/table1/general-s$s-ppp"); done

eval_one() {  # row orca-dir
  local dir="$res/eval/$1"
  [ -f "$dir/summary.json" ] && return 0
  # The row's planners as Table I ran them; a policy by its file name under the committed ones.
  local planners
  planners=$(/usr/bin/python3 - "$2/summary.json" <<'PY'
import json, os, sys
s = json.load(open(sys.argv[1]))
local = s["local"]
if local.startswith("sac:"):
    name = os.path.basename(local[4:])
    for d in ("experiments/results/table1/policies", "experiments/results/general/policies"):
        if os.path.exists(os.path.join(d, name)):
            local = "sac:" + os.path.join(d, name)
            break
    else:
        sys.exit("no committed policy " + name)
print(local, s["global"])
PY
)
  read -r local global <<<"$planners"
  local tmp="runs/crowds-eval/$1"
  rm -rf "$tmp"
  "$socnav" eval configs/eval/table1_sfm.yaml --local "$local" --global "$global" --out "$tmp" \
    --quiet >/dev/null
  mkdir -p "$dir"
  cp "$tmp/summary.json" "$dir/summary.json.tmp" && mv "$dir/summary.json.tmp" "$dir/summary.json"
  echo "crowds: $1 $(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['pooled']['sr'])" "$dir/summary.json")"
}

for row in "${rows[@]}"; do
  eval_one "${row%%:*}" "${row#*:}" &
  while (($(jobs -rp | wc -l) >= jobs)); do wait -n; done
done
wait
/usr/bin/python3 experiments/crowds/table.py "$res"
