#!/usr/bin/env bash
# Sets up (packages, build) and runs the main job on the built-in default: a generated floor
# plan (no map files needed). Outputs go to out/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh release
export OPENBLAS_NUM_THREADS=1
socnav=build/apps/socnav/socnav
out=out/demo
mkdir -p "$out"
map="${1:-proc:7}"
echo "== socnav maps info $map"
"$socnav" maps info "$map"
echo "== socnav maps render $map --episode 0 --out $out/episode0.png"
"$socnav" maps render "$map" --episode 0 --out "$out/episode0.png"
echo "== socnav bench plan --maps proc --plans 200"
"$socnav" bench plan --maps proc --plans 200
echo "== socnav eval configs/eval/quick.yaml: straight vs DWA on the same generated-plan episodes"
for local in straight dwa; do
  "$socnav" eval configs/eval/quick.yaml --local "$local" --out "$out/eval-$local" --force --quiet |
    grep -E "^\| (planner|$local) "
done
echo "wrote $out/episode0.png and $out/eval-{straight,dwa}/"
