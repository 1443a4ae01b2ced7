#!/usr/bin/env bash
# Samples a training run's resident memory: starts `socnav train ARGS...` and writes
# "t_s rss_kib env_steps" every PERIOD seconds (env_steps from the run's last metrics line).
#   PERIOD=30 bash sample_rss.sh OUT.tsv RUN_DIR socnav train CONFIG ... --out RUN_DIR
set -euo pipefail
out="$1" run="$2"; shift 2
period="${PERIOD:-30}"
"$@" & pid=$!
echo "t_s rss_kib env_steps" >"$out"
start=$(date +%s)
while kill -0 "$pid" 2>/dev/null; do
  rss=$(awk '/^VmRSS/ {print $2}' "/proc/$pid/status" 2>/dev/null || echo 0)
  steps=$(tail -n 1 "$run/metrics.jsonl" 2>/dev/null | grep -o '"env_steps":[0-9]*' | cut -d: -f2 || true)
  echo "$(($(date +%s) - start)) ${rss:-0} ${steps:-0}" >>"$out"
  sleep "$period"
done
wait "$pid"
