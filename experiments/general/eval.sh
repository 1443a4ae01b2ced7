#!/usr/bin/env bash
# The general preset's record (issue 28): every planner on Table I's test split and on the
# held-out layouts of configs/eval/unseen.yaml, each evaluation kept as
# experiments/results/general/eval/<split>/<row>/summary.json (a kept one is not rerun), then
# table.md / table.json (table.py). Policies are the committed exports under
# experiments/results/general/policies/ (general-s<seed>.ckpt), Table I's and the sweep's.
#
#   bash experiments/general/eval.sh [--socnav BIN] [--jobs N]
set -euo pipefail
# configs/eval/unseen.yaml names the Willow map relative to the repository root (the working
# folder eval_args.sh sets).
source "$(dirname "$0")/../eval_args.sh" "$@"
res=experiments/results/general
t1=experiments/results/table1/policies
sweep=experiments/sweeps/rrl-memory-lr-ratio/policies

# row name, local planner, global planner
rows=(dwa:dwa:none dwa-ppp:dwa:ppp straight:straight:none straight-ppp:straight:ppp)
for p in "$res"/policies/general-s*.ckpt; do
  [ -e "$p" ] || continue
  s=$(basename "$p" .ckpt)
  rows+=("$s:sac:$p:none" "$s-ppp:sac:$p:ppp")
done
# Our later presets, with PPP only: general_close.yaml (close-s<seed>, exported here), its
# layout-count curve (ccurve<N>-s<seed>: general_close.yaml on configs/scenes/general-<N>.yaml),
# general_curriculum.yaml (curriculum-s<seed>)
# and general_observed.yaml (issue 31's, exported under experiments/results/unknown/policies/).
for p in "$res"/policies/close-s*.ckpt "$res"/policies/ccurve*-s*.ckpt "$res"/policies/curriculum-s*.ckpt \
  experiments/results/unknown/policies/observed-s*.ckpt; do
  [ -e "$p" ] || continue
  rows+=("$(basename "$p" .ckpt)-ppp:sac:$p:ppp")
done
# general.yaml's layout-count curve (curve<N>-s<seed>) and the time-to-collision reward
# (ttc-s<seed>) were evaluated before the replanner fix of d3f07b4: their summaries are kept
# apart, in experiments/results/general/eval-before-fix/, and not redone here.
for s in 0 5 6; do rows+=("tuned-s$s-ppp:sac:$sweep/tuned-s$s.ckpt:ppp"); done
for s in 0 1 2; do rows+=("memory-s$s-ppp:sac:$t1/memory-s$s.ckpt:ppp"); done

eval_one() {  # split config row local global
  local dir="$res/eval/$1/$3"
  [ -f "$dir/summary.json" ] && return 0
  local tmp="runs/general-eval/$1/$3"
  rm -rf "$tmp"
  "$socnav" eval "$2" --local "$4" --global "$5" --out "$tmp" >/dev/null
  mkdir -p "$dir"
  cp "$tmp/summary.json" "$dir/summary.json.tmp" && mv "$dir/summary.json.tmp" "$dir/summary.json"
  echo "general: $1 $3 $(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['pooled']['sr'])" "$dir/summary.json")"
}

for split in table1 unseen; do
  for row in "${rows[@]}"; do
    parse_row "$row"
    eval_one "$split" "configs/eval/$split.yaml" "$name" "$local" "$global" &
    while (($(jobs -rp | wc -l) >= jobs)); do wait -n; done
  done
done
wait
/usr/bin/python3 experiments/general/table.py "$res"
