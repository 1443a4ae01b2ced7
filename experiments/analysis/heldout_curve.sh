#!/usr/bin/env bash
# Re-evaluates every checkpoint a `socnav train` run kept (checkpoint.keep_last large enough to
# keep them all) on several validation sets, for a learning curve with less noise than the
# run's own validation (one set of 500 episodes: about +-1 point at 95 %). Writes
# RUN/heldout.jsonl, one line per checkpoint in validation.jsonl's form ("env_steps",
# "pooled": {"sr", "episodes", ...} summed over the sets, "sets": {seed: sr}), and the same for
# each baseline (a "baseline" line), so that
#
#   experiments/plot/learning_curve.sh RUN out.png --validation RUN/heldout.jsonl
#
# plots it. Checkpoints already in heldout.jsonl are skipped, so it can run while training goes
# on and be rerun. Each set is `configs/eval/val.yaml eval.seed=S` (about 5 s per checkpoint and
# set on one thread).
#
#   experiments/analysis/heldout_curve.sh RUN [--seeds 1000,2000,3000] [--baseline straight]
#                                             [--every N] [--socnav BIN] [-- key=value ...]
#
# Keys after `--` go to every evaluation (a run trained with a different sensor, say).
# --every N keeps only checkpoints whose env steps are a multiple of N (e.g. 500000), and the
# last one (the end of the run).
set -euo pipefail
if (($# < 1)); then
  sed -n '2,20p' "$0" >&2
  exit 2
fi
run="$1"; shift
seeds="1000,2000,3000"
baselines=(straight)
every=0
socnav="$(dirname "$0")/../../build/apps/socnav/socnav"
overrides=()
while (($#)); do
  case "$1" in
    --seeds) seeds="$2"; shift 2 ;;
    --baseline) baselines+=("$2"); shift 2 ;;
    --every) every="$2"; shift 2 ;;
    --socnav) socnav="$2"; shift 2 ;;
    --) shift; overrides=("$@"); break ;;
    *) echo "$0: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -d "$run/checkpoints" ] || { echo "$0: $run/checkpoints: no such folder" >&2; exit 2; }
[ -x "$socnav" ] || { echo "$0: $socnav: not built (cmake --build build)" >&2; exit 2; }
command -v jq >/dev/null || { echo "$0: needs jq (apt-get install jq)" >&2; exit 2; }
export OPENBLAS_NUM_THREADS=1
out="$run/heldout.jsonl"
touch "$out"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
IFS=',' read -r -a seed_list <<< "$seeds"

# One line for `planner` (labelled by `key`: "checkpoint" or "baseline") from one eval per set.
evaluate() {
  local key="$1" label="$2" planner="$3" extra="$4"
  local files=()
  for s in "${seed_list[@]}"; do
    "$socnav" eval configs/eval/val.yaml eval.seed="$s" "${overrides[@]+"${overrides[@]}"}" \
      --local "$planner" --threads 1 --quiet --force --out "$tmp/$s" >/dev/null 2>"$tmp/err" ||
      { cat "$tmp/err" >&2; exit 1; }
    files+=("$tmp/$s/summary.json")
  done
  # Counts are summed over the sets and the rates recomputed from the sums.
  local sets
  sets="$(for i in "${!seed_list[@]}"; do
            jq -c --arg s "${seed_list[$i]}" '{($s): .pooled.sr}' "${files[$i]}"; done | jq -cs add)"
  jq -cs --arg key "$key" --arg name "$label" --argjson extra "$extra" --argjson sets "$sets" '
    def pct(x): (1000 * x / .episodes | round) / 10;
    (map(.pooled) | {episodes: (map(.episodes) | add), success: (map(.success) | add),
                     collision: (map(.collision) | add), timeout: (map(.timeout) | add)})
    | (. + {sr: pct(.success), co: pct(.collision), to: pct(.timeout)}) as $p
    | {($key): $name} + $extra + {sr: $p.sr, pooled: $p, sets: $sets}' "${files[@]}" >> "$out"
}

for b in "${baselines[@]}"; do
  grep -q "\"baseline\":\"$b\"" "$out" && continue
  evaluate baseline "$b" "$b" '{}'
  echo "baseline $b: $(tail -n 1 "$out" | jq -r .pooled.sr) %" >&2
done
n=0
last="$(ls -d "$run"/checkpoints/ckpt-*/ | tail -n 1)"
for dir in "$run"/checkpoints/ckpt-*/; do
  name="$(basename "$dir")"
  [ -f "$dir/learner.ckpt" ] || continue
  steps=$((10#${name#ckpt-}))
  [ "$dir" != "$last" ] && ((every > 0 && steps % every != 0)) && continue
  grep -q "\"checkpoint\":\"$name\"" "$out" && continue
  evaluate checkpoint "$name" "sac:$dir/learner.ckpt" "{\"env_steps\": $steps}"
  echo "$name: $(tail -n 1 "$out" | jq -r '"\(.pooled.sr) % \(.sets)"')" >&2
  n=$((n + 1))
done
echo "wrote $out ($n new checkpoints)" >&2
