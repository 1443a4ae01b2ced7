#!/usr/bin/env bash
# Two local planners on the same validation sets, with the sign test over all their episodes:
# configs/eval/val.yaml at each eval seed (500 episodes a set, about 5 s a set on one thread),
# then paired.py on the pooled episodes (and each set's split).
#
#   experiments/analysis/compare_policies.sh PLANNER_A PLANNER_B --out DIR
#       [--seeds 1000,2000,3000] [--socnav BIN] [-- key=value ...]
#
# A planner is what `socnav eval --local` takes (sac:policy.ckpt, straight, dwa). The evaluations
# stay in DIR/a-<seed>/ and DIR/b-<seed>/; the report is DIR/paired.txt. Keys after `--` go to
# every evaluation.
set -euo pipefail
if (($# < 2)); then
  sed -n '2,11p' "$0" >&2
  exit 2
fi
planner_a="$1"; planner_b="$2"; shift 2
seeds="1000,2000,3000"
out=""
socnav="$(dirname "$0")/../../build/apps/socnav/socnav"
overrides=()
while (($#)); do
  case "$1" in
    --seeds) seeds="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --socnav) socnav="$2"; shift 2 ;;
    --) shift; overrides=("$@"); break ;;
    *) echo "$0: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -n "$out" ] || { echo "$0: --out DIR is needed" >&2; exit 2; }
[ -x "$socnav" ] || { echo "$0: $socnav: not built (cmake --build build)" >&2; exit 2; }
export OPENBLAS_NUM_THREADS=1
mkdir -p "$out"
IFS=',' read -r -a seed_list <<< "$seeds"
files_a=(); files_b=()
for s in "${seed_list[@]}"; do
  for side in a b; do
    planner="$planner_a"; [ "$side" = a ] || planner="$planner_b"
    "$socnav" eval configs/eval/val.yaml eval.seed="$s" "${overrides[@]+"${overrides[@]}"}" \
      --local "$planner" --threads 1 --quiet --force --out "$out/$side-$s" >/dev/null \
      2>"$out/eval.err" || { cat "$out/eval.err" >&2; exit 1; }
  done
  files_a+=("$out/a-$s/episodes.csv"); files_b+=("$out/b-$s/episodes.csv")
done
join() { local IFS=,; echo "$*"; }
{
  echo "A: $planner_a"
  echo "B: $planner_b"
  echo "sets: configs/eval/val.yaml eval.seed=$seeds ${overrides[*]+"${overrides[*]}"}"
  /usr/bin/python3 "$(dirname "$0")/paired.py" "$(join "${files_a[@]}")" "$(join "${files_b[@]}")"
} > "$out/paired.txt.tmp"
mv "$out/paired.txt.tmp" "$out/paired.txt"
rm -f "$out/eval.err"
cat "$out/paired.txt"
