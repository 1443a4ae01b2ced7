#!/usr/bin/env bash
# Issue 28's real buildings beyond ../shared/maps/ros: every ROS map_server map under MAPS_DIR
# (one folder per building, each with its .yaml and image) with configs/eval/unseen.yaml's crowds
# (3-10 pedestrians, both modes, 10 episodes a cell), for the heuristics and our presets, then
# buildings_table.py. The maps are public but not ours, so they are not in the repository:
# experiments/general/README.md ("Real buildings") says where each one comes from.
#
#   bash experiments/general/buildings.sh MAPS_DIR [--socnav BIN] [--jobs N]
set -euo pipefail
maps="$(cd "${1:?usage: buildings.sh MAPS_DIR [--socnav BIN] [--jobs N]}" && pwd)"
shift
source "$(dirname "$0")/../eval_args.sh" "$@"
res=experiments/results/general/buildings
pol=experiments/results/general/policies
t1=experiments/results/table1/policies
sweep=experiments/sweeps/rrl-memory-lr-ratio/policies

# The scene set: each building's map, in name order.
mkdir -p runs/buildings
set_file=runs/buildings/scenes.yaml
{
  echo "name: buildings"
  echo "splits:"
  echo "  test:"
  for y in "$maps"/*/*.yaml; do echo "    - $y"; done
} >"$set_file.tmp"
mv "$set_file.tmp" "$set_file"

rows=(dwa-ppp:dwa:ppp straight-ppp:straight:ppp)
for p in "$pol"/close-s*.ckpt "$pol"/ccurveunlimited-s*.ckpt "$pol"/curriculum-s*.ckpt "$t1"/memory-s*.ckpt \
  "$sweep"/tuned-s*.ckpt; do
  [ -e "$p" ] || continue
  rows+=("$(basename "$p" .ckpt)-ppp:sac:$p:ppp")
done

eval_one() {  # row local global
  local dir="$res/eval/$1"
  [ -f "$dir/summary.json" ] && return 0
  local tmp="runs/buildings/$1"
  rm -rf "$tmp"
  "$socnav" eval configs/eval/unseen.yaml eval.scene_set="$set_file" --local "$2" --global "$3" \
    --out "$tmp" >/dev/null
  mkdir -p "$dir"
  cp "$tmp/summary.json" "$dir/summary.json.tmp" && mv "$dir/summary.json.tmp" "$dir/summary.json"
  echo "buildings: $1 $(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['pooled']['sr'])" "$dir/summary.json")"
}

for row in "${rows[@]}"; do
  parse_row "$row"
  eval_one "$name" "$local" "$global" &
  while (($(jobs -rp | wc -l) >= jobs)); do wait -n; done
done
wait
/usr/bin/python3 experiments/general/buildings_table.py "$res"
