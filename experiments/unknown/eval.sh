#!/usr/bin/env bash
# What not knowing the layout costs (issue 31): every planner on Table I's test split with the
# map known (global.map_knowledge full, the protocol) and with only what the robot has seen
# (observed), and some rows also observed with a blurred prior (global.observed_prior blurred),
# each evaluation kept as experiments/results/unknown/eval/<knowledge>/<row>/
# summary.json (a kept one is not rerun), then table.md / table.json (table.py).
#
#   bash experiments/unknown/eval.sh [--socnav BIN] [--jobs N]
set -euo pipefail
source "$(dirname "$0")/../eval_args.sh" "$@"
res=experiments/results/unknown
t1=experiments/results/table1/policies
gen=experiments/results/general/policies

# row name, local planner, global planner
rows=(straight-astar:straight:astar straight-ppp:straight:ppp dwa-astar:dwa:astar dwa-ppp:dwa:ppp)
for s in 0 1 2; do rows+=("rrl-ppp-s$s-ppp:sac:$t1/rrl-ppp-s$s.ckpt:ppp"); done
for s in 0 1 2; do rows+=("rrl-astar-s$s-astar:sac:$t1/rrl-astar-s$s.ckpt:astar"); done
for s in 0 1 2; do rows+=("memory-s$s-ppp:sac:$t1/memory-s$s.ckpt:ppp"); done
# No global planner: the first plan (on the first view, when observed) is kept all episode.
for s in 0 1 2; do rows+=("rrl-s$s:sac:$t1/rrl-s$s.ckpt:none"); done
for s in 0 1 2; do rows+=("rl-baseline-s$s:sac:$t1/rl-baseline-s$s.ckpt:none"); done
sweep=experiments/sweeps/rrl-memory-lr-ratio/policies
for s in 0 5 6; do rows+=("tuned-s$s-ppp:sac:$sweep/tuned-s$s.ckpt:ppp"); done
for s in 0 1 2; do rows+=("general-s$s-ppp:sac:$gen/general-s$s.ckpt:ppp"); done
# The preset trained on observed layouts (configs/train/general_observed.yaml), when exported.
for p in "$res"/policies/observed-s*.ckpt; do
  [ -e "$p" ] && rows+=("$(basename "$p" .ckpt)-ppp:sac:$p:ppp")
done

# The rows also evaluated with a blurred prior: the heuristics and our observed preset.
prior_rows=" straight-astar straight-ppp dwa-ppp observed-s0-ppp observed-s1-ppp observed-s2-ppp "

eval_one() {  # knowledge row local global
  local dir="$res/eval/$1/$2"
  [ -f "$dir/summary.json" ] && return 0
  local tmp="runs/unknown-eval/$1/$2" knowledge=("global.map_knowledge=$1")
  [ "$1" = blurred ] && knowledge=(global.map_knowledge=observed global.observed_prior=blurred)
  rm -rf "$tmp"
  "$socnav" eval configs/eval/table1.yaml --local "$3" --global "$4" \
    "${knowledge[@]}" --out "$tmp" >/dev/null
  mkdir -p "$dir"
  cp "$tmp/summary.json" "$dir/summary.json.tmp" && mv "$dir/summary.json.tmp" "$dir/summary.json"
  echo "unknown: $1 $2 $(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['pooled']['sr'])" "$dir/summary.json")"
}

for row in "${rows[@]}"; do
  parse_row "$row"
  knowledges=(full observed)
  [[ "$prior_rows" == *" $name "* ]] && knowledges+=(blurred)
  for knowledge in "${knowledges[@]}"; do
    eval_one "$knowledge" "$name" "$local" "$global" &
    while (($(jobs -rp | wc -l) >= jobs)); do wait -n; done
  done
done
wait
/usr/bin/python3 experiments/unknown/table.py "$res"
