#!/usr/bin/env bash
# Issue 30's further rows, all with the replanner fix of d3f07b4: the mixed-crowd presets
# (configs/train/general_mix.yaml, general_close.yaml with crowd.model=mix) against general.yaml
# on ORCA and social-force crowds, pedestrians who give way (crowd.step_aside_after_s 1.0)
# against the protocol's crowd, and pedestrians who wait on social-force crowds. Each
# evaluation kept as experiments/results/crowds/more/<row>/summary.json (a kept one is not rerun);
# the ORCA rows without step-aside are experiments/results/unknown/eval/full/<row>.
#
#   bash experiments/crowds/more.sh [--socnav BIN] [--jobs N]
set -euo pipefail
source "$(dirname "$0")/../eval_args.sh" "$@"
res=experiments/results/crowds/more
gen=experiments/results/general/policies
mix=experiments/results/crowds/policies

# row | eval config | local | global | overrides
rows=()
# general_mix.yaml (mix-s<seed>) and general_close.yaml on mixed crowds (closemix-s<seed>: trained
# with crowd.model=mix).
for p in "$mix"/mix-s*.ckpt "$mix"/closemix-s*.ckpt; do
  [ -e "$p" ] || continue
  s=$(basename "$p" .ckpt)
  rows+=("$s-ppp|table1|sac:$p|ppp|" "$s-ppp-sfm|table1_sfm|sac:$p|ppp|")
done
rows+=("general-s0-ppp-sfm|table1_sfm|sac:$gen/general-s0.ckpt|ppp|")
rows+=("general-s0-ppp-aside|table1|sac:$gen/general-s0.ckpt|ppp|crowd.step_aside_after_s=1.0")
rows+=("straight-ppp-aside|table1|straight|ppp|crowd.step_aside_after_s=1.0")
rows+=("dwa-ppp-aside|table1|dwa|ppp|crowd.step_aside_after_s=1.0")
# Pedestrians who wait: a third of them stand 2-8 s at each goal they reach (crowd.wait_share),
# on social-force crowds, for the best preset's seed 0 and the heuristics.
wait=crowd.wait_share=0.33
rows+=("close-s0-ppp-sfm-wait|table1_sfm|sac:$gen/close-s0.ckpt|ppp|$wait")
rows+=("straight-ppp-sfm-wait|table1_sfm|straight|ppp|$wait")
rows+=("dwa-ppp-sfm-wait|table1_sfm|dwa|ppp|$wait")

eval_one() {  # row config local global overrides
  local dir="$res/$1"
  [ -f "$dir/summary.json" ] && return 0
  local tmp="runs/crowds-more/$1"
  rm -rf "$tmp"
  # shellcheck disable=SC2086  # the overrides are words
  "$socnav" eval "configs/eval/$2.yaml" --local "$3" --global "$4" $5 --out "$tmp" --quiet >/dev/null
  mkdir -p "$dir"
  cp "$tmp/summary.json" "$dir/summary.json.tmp" && mv "$dir/summary.json.tmp" "$dir/summary.json"
  echo "crowds: $1 $(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['pooled']['sr'])" "$dir/summary.json")"
}

for row in "${rows[@]}"; do
  IFS='|' read -r name config local global overrides <<<"$row"
  eval_one "$name" "$config" "$local" "$global" "$overrides" &
  while (($(jobs -rp | wc -l) >= jobs)); do wait -n; done
done
wait
