#!/usr/bin/env bash
# Sets up (packages, build) and runs the main job on the built-in default: a ten-minute training
# run of the RRL preset (configs/train/quick.yaml: the iGibson maps when present, else generated
# floor plans), then its evaluation beside DWA and the straight waypoint follower on the same
# test episodes (configs/eval/main.yaml), printed as one table. Outputs go to out/demo/; a
# rerun replaces them.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh release
export OPENBLAS_NUM_THREADS=1
socnav=build/apps/socnav/socnav
out=out/demo
mkdir -p "$out"
rm -rf "$out/train"
echo "== socnav train configs/train/quick.yaml --out $out/train   (10 minutes)"
"$socnav" train configs/train/quick.yaml --out "$out/train"
ckpt="$out/train/checkpoints/best.ckpt"
echo "== socnav eval configs/eval/main.yaml: the trained policy, DWA and straight on the same episodes"
table="$out/table.md"
rm -f "$table"
for local in "sac:$ckpt" dwa straight; do
  name="${local%%:*}"
  "$socnav" eval configs/eval/main.yaml --local "$local" --out "$out/eval-$name" --force --quiet \
    > "$out/eval-$name.log"
  # The pooled row of each planner, under the first one's description and header.
  rows=$(grep -E '^\|' "$out/eval-$name/table.md")
  if [ ! -s "$table" ]; then
    sed -n 3p "$out/eval-$name/table.md" > "$table"
    echo >> "$table"
    echo "$rows" | sed -n 1,2p >> "$table"
  fi
  echo "$rows" | sed -n 3p >> "$table"
done
cat "$table"
echo "wrote $out/train/ (metrics.jsonl, checkpoints, TensorBoard events), $out/eval-{sac,dwa,straight}/ and $table"
