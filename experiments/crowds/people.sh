#!/usr/bin/env bash
# Issue 30's crowds that behave more like people: every committed Table I policy, our presets and
# the heuristics on Table I's episodes with social-force pedestrians in groups, half the groups
# talking at their goals and a third of those alone waiting (configs/eval/table1_people.yaml),
# and a few rows with the same crowd moved by ORCA (table1_people_orca.yaml). The general_people
# preset (trained on such crowds, configs/train/general_people.yaml) on both, and on Table I's
# plain ORCA split. Each evaluation kept as
# experiments/results/crowds/people/<split>/<row>/summary.json (a kept one is not rerun); then
# people_table.py.
#
#   bash experiments/crowds/people.sh [--socnav BIN] [--jobs N]
set -euo pipefail
source "$(dirname "$0")/../eval_args.sh" "$@"
res=experiments/results/crowds/people
t1=experiments/results/table1/policies
gen=experiments/results/general/policies
mine=experiments/results/crowds/policies

# split | row | local | global
rows=()
for r in straight-ppp:straight:ppp dwa-ppp:dwa:ppp straight:straight:none dwa:dwa:none; do
  IFS=: read -r name local global <<<"$r"
  rows+=("table1_people|$name|$local|$global")
done
# Our presets, every committed seed: general_close's three of issue 28 and, as a twin for the
# pairing, a fourth kept here (its ORCA and SFM rows are evaluated here too).
seeds() { for p in "$@"; do [ -e "$p" ] && basename "$p" .ckpt | sed 's/.*-s//'; done; }
people_seeds=$(seeds "$mine"/people-s*.ckpt)
close_policies=$(ls "$gen"/close-s*.ckpt "$mine"/close-s*.ckpt 2>/dev/null)
for p in "$mine"/close-s*.ckpt; do
  [ -e "$p" ] || continue
  s=$(basename "$p" .ckpt)
  rows+=("table1|$s-ppp|sac:$p|ppp" "table1_sfm|$s-ppp|sac:$p|ppp")
done
for p in $close_policies; do rows+=("table1_people|$(basename "$p" .ckpt)-ppp|sac:$p|ppp"); done
for s in $people_seeds; do rows+=("table1_people|people-s$s-ppp|sac:$mine/people-s$s.ckpt|ppp"); done
# Table I's rows as Table I ran them (experiments/table1/README.md).
for s in 0 1 2; do
  rows+=("table1_people|memory-ppp-s$s|sac:$t1/memory-s$s.ckpt|ppp")
  rows+=("table1_people|rrl-ppp-s$s|sac:$t1/rrl-ppp-s$s.ckpt|ppp")
  rows+=("table1_people|rrl-s$s|sac:$t1/rrl-s$s.ckpt|none")
  rows+=("table1_people|rrl-astar-s$s|sac:$t1/rrl-astar-s$s.ckpt|astar")
  rows+=("table1_people|rl-baseline-s$s|sac:$t1/rl-baseline-s$s.ckpt|none")
done
# The same crowd moved by ORCA, and the people preset on Table I's protocol crowd.
rows+=("table1_people_orca|straight-ppp|straight|ppp" "table1_people_orca|dwa-ppp|dwa|ppp")
for p in $close_policies; do rows+=("table1_people_orca|$(basename "$p" .ckpt)-ppp|sac:$p|ppp"); done
for s in $people_seeds; do
  rows+=("table1_people_orca|people-s$s-ppp|sac:$mine/people-s$s.ckpt|ppp")
  rows+=("table1|people-s$s-ppp|sac:$mine/people-s$s.ckpt|ppp")
  rows+=("table1_sfm|people-s$s-ppp|sac:$mine/people-s$s.ckpt|ppp")
done

eval_one() {  # split row local global
  local dir="$res/$1/$2"
  [ -f "$dir/summary.json" ] && return 0
  local tmp="runs/crowds-people/$1/$2"
  rm -rf "$tmp"
  "$socnav" eval "configs/eval/$1.yaml" --local "$3" --global "$4" --out "$tmp" --quiet >/dev/null
  mkdir -p "$dir"
  cp "$tmp/summary.json" "$dir/summary.json.tmp" && mv "$dir/summary.json.tmp" "$dir/summary.json"
  echo "people: $1 $2 $(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['pooled']['sr'])" "$dir/summary.json")"
}

for row in "${rows[@]}"; do
  IFS='|' read -r split name local global <<<"$row"
  eval_one "$split" "$name" "$local" "$global" &
  while (($(jobs -rp | wc -l) >= jobs)); do wait -n; done
done
wait
/usr/bin/python3 experiments/crowds/people_table.py
