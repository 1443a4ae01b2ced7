#!/usr/bin/env bash
# Table I end to end (issue 20): trains every learned row of the paper with several seeds, picks
# each run's checkpoint by its own validation, evaluates every row on configs/eval/table1.yaml,
# exports the evaluated policies and writes table1.md / table1.json. Resumable: run it again
# after an interruption and it goes on where it stopped (finished runs and evaluations are kept).
#
#   bash experiments/table1/run.sh                      # the full experiment (hours)
#   bash experiments/table1/run.sh --stage train        # only the training runs
#   bash experiments/table1/run.sh --seeds 1 --budget-steps 4000 --episodes 1 --out /tmp/t1
#                                                        # the plumbing at a tiny budget (tests)
# Options: --stage train|eval|table|all, --seeds N (3), --budget-steps N (3,000,000 env steps per
# run: the plateau of the curves in experiments/rrl/), --episodes N (50 per table cell),
# --out DIR (runs/table1; the committed table and policies go to experiments/results/table1
# unless --results DIR), --socnav BIN, --jobs N (runs at once, 1), --nice N, --eval-set KEY=VALUE
# (an override for every evaluation; repeatable), and key=value overrides passed to every
# training run.
set -euo pipefail
root="${SOCNAV_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}"  # SOCNAV_ROOT: when run from a copy
stage=all seeds=3 budget=3000000 episodes=50 out="$root/runs/table1" results="" jobs=1 nice_level=0
socnav="$root/build/apps/socnav/socnav"
extra=() eval_extra=()
while (($#)); do
  case "$1" in
    --stage) stage="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --budget-steps) budget="$2"; shift 2 ;;
    --episodes) episodes="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --results) results="$2"; shift 2 ;;
    --socnav) socnav="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --nice) nice_level="$2"; shift 2 ;;
    --eval-set) eval_extra+=("$2"); shift 2 ;;
    *=*) extra+=("$1"); shift ;;
    *) echo "table1: unknown option '$1'" >&2; exit 2 ;;
  esac
done
[ -n "$results" ] || results="$out/results"
[ "$out" != "$root/runs/table1" ] || results="$root/experiments/results/table1"
export OPENBLAS_NUM_THREADS=1
mkdir -p "$out/train" "$out/eval" "$results/policies"

# The learned rows: run name, training preset.
rows=(rrl:rrl rrl-astar:rrl_astar rrl-ppp:rrl_ppp rl-baseline:rl_baseline memory:rrl_memory)

run_jobs() {  # function, then one job per argument ("arg1 arg2 ..."), $jobs at a time
  local fn="$1" job
  shift
  for job in "$@"; do
    # shellcheck disable=SC2086
    "$fn" $job &
    while (($(jobs -rp | wc -l) >= jobs)); do wait -n || exit 1; done
  done
  wait
}

train_one() {  # name preset seed
  local dir="$out/train/$1-s$3"
  [ -f "$dir/done" ] && return 0
  # A run whose policy is already exported (committed) is not trained again.
  [ -f "$results/policies/$1-s$3.ckpt" ] && return 0
  local resume=()
  [ -f "$dir/checkpoints/latest" ] && resume=(--resume)
  echo "table1: train $1 seed $3 -> $dir" >&2
  nice -n "$nice_level" "$socnav" train "$root/configs/train/$2.yaml" \
    env.seed="$3" learner.seed="$3" train.seed="$3" replay.seed="$3" train.budget_minutes=0 \
    "${extra[@]}" --budget-steps "$budget" --out "$dir" --quiet "${resume[@]}" \
    >>"$out/train/$1-s$3.log" 2>&1
  "$socnav" --version >"$dir/version" 2>/dev/null || true  # the binary's commit, not the tree's
  touch "$dir/done"
}

if [ "$stage" = train ] || [ "$stage" = all ]; then
  # Seed-major, so that every row has its first seed before any has its third.
  pending=()
  for ((s = 0; s < seeds; s++)); do
    for r in "${rows[@]}"; do pending+=("${r%%:*} ${r#*:} $s"); done
  done
  run_jobs train_one "${pending[@]}"
fi

# ---------------------------------------------------------------------------------------------
# Evaluation: every row of the paper's table and ours on configs/eval/table1.yaml. A learned
# row is evaluated through the exported policy (the file that is committed), so that
# `socnav eval ... --local sac:<policy> --global <planner>` reproduces it exactly.
# Row, training run (or a classical local planner), global planner.
eval_rows=(
  rrl-ppp:rrl-ppp:ppp rrl-astar:rrl-astar:astar rrl:rrl:none rl-baseline:rl-baseline:none
  rrl-prime-ppp:rrl:ppp rl-baseline-ppp:rl-baseline:ppp rrl-prime-astar:rrl:astar
  memory:memory:none memory-ppp:memory:ppp
  dwa:@dwa:none dwa-ppp:@dwa:ppp dwa-astar:@dwa:astar straight:@straight:none
  straight-ppp:@straight:ppp
)

eval_one() {  # row local global
  local dir="$out/eval/$1" kept="$results/eval/$1"
  [ -f "$kept/summary.json" ] && return 0
  if [ ! -f "$dir/summary.json" ]; then
    echo "table1: eval $1 ($2, global $3) -> $dir" >&2
    # From the repository root, so that the policy is named as a reader would name it.
    (cd "$root" && nice -n "$nice_level" "$socnav" eval configs/eval/table1.yaml \
      eval.episodes="$episodes" "${eval_extra[@]}" --local "$2" --global "$3" --out "$dir" \
      --quiet >>"$out/eval/$1.log" 2>&1)
  fi
  # The summary (pooled, per mode, per scene) is kept with the results: the table is made from
  # these, and a row is not evaluated again while its summary is there.
  mkdir -p "$kept"
  cp "$dir/summary.json" "$kept/.summary.json.tmp" && mv "$kept/.summary.json.tmp" "$kept/summary.json"
}

in_root() {  # a path under the repository root relative to it, any other as it is
  case "$1" in "$root"/*) echo "${1#"$root"/}" ;; *) echo "$1" ;; esac
}

if [ "$stage" = eval ] || [ "$stage" = all ]; then
  pending=()
  for ((s = 0; s < seeds; s++)); do
    for r in "${rows[@]}"; do
      name="${r%%:*}" run="$out/train/${r%%:*}-s$s" policy="$results/policies/${r%%:*}-s$s.ckpt"
      [ -f "$policy" ] && continue
      [ -f "$run/done" ] || { echo "table1: $name seed $s is not trained yet; skipped" >&2; continue; }
      # The run's record stays with its policy: its resolved config, its validations (the
      # checkpoint pick), the binary that trained it, its wall time and env steps.
      mkdir -p "$results/runs/$name-s$s"
      cp "$run/config.yaml" "$run/validation.jsonl" "$results/runs/$name-s$s/"
      [ ! -f "$run/version" ] || cp "$run/version" "$results/runs/$name-s$s/"
      /usr/bin/python3 "$root/experiments/table1/table.py" --record "$run" \
        >"$results/runs/$name-s$s/train.json"
      "$socnav" export "$run" --out "$policy" >&2
    done
    for e in "${eval_rows[@]}"; do
      IFS=: read -r row src global <<<"$e"
      if [ "${src:0:1}" = @ ]; then
        ((s == 0)) && pending+=("$row ${src:1} $global")  # deterministic: one run
      elif [ -f "$results/policies/$src-s$s.ckpt" ]; then
        pending+=("$row-s$s sac:$(in_root "$results/policies/$src-s$s.ckpt") $global")
      fi
    done
  done
  run_jobs eval_one "${pending[@]}"
fi

if [ "$stage" = table ] || [ "$stage" = all ]; then
  /usr/bin/python3 "$root/experiments/table1/table.py" "$results/eval" --seeds "$seeds" \
    --out "$results" --train "$out/train"
fi
