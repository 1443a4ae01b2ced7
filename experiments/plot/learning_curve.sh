#!/usr/bin/env bash
# The learning curve of a `socnav train` run folder as a PNG: validation SR against env steps
# and against wall-clock minutes, with the run's validation baselines (validation.jsonl lines
# with "baseline") and any given with --baseline as dashed lines. --validation FILE plots
# another file of that form instead (experiments/analysis/heldout_curve.sh's heldout.jsonl).
#
#   experiments/plot/learning_curve.sh runs/rrl out.png [--baseline straight=91] [--title T]
#                                      [--validation runs/rrl/heldout.jsonl] [--yrange 80:100]
#
# Needs jq and gnuplot (Debian: jq, gnuplot-nox; installed when missing).
set -euo pipefail
if (($# < 2)); then
  echo "usage: $0 RUN_DIR OUT.png [--baseline NAME=SR ...] [--title TEXT] [--validation FILE] [--yrange LO:HI]" >&2
  exit 2
fi
run="$1"; out="$2"; shift 2
title="$(basename "$run")"
extra=()
validation="$run/validation.jsonl"
yrange="0:100"
while (($#)); do
  case "$1" in
    --baseline) extra+=("$2"); shift 2 ;;
    --title) title="$2"; shift 2 ;;
    --validation) validation="$2"; shift 2 ;;
    --yrange) yrange="$2"; shift 2 ;;
    *) echo "$0: unknown argument $1" >&2; exit 2 ;;
  esac
done
for f in "$run/metrics.jsonl" "$validation"; do
  [ -s "$f" ] || { echo "$0: $f: missing or empty" >&2; exit 2; }
done
missing=()
command -v jq >/dev/null || missing+=(jq)
command -v gnuplot >/dev/null || missing+=(gnuplot-nox)
if ((${#missing[@]})); then
  sudo_cmd=(); [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends \
    "${missing[@]}" >/dev/null
fi

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
# Wall-clock per logged env step, summed over sessions (wall_s restarts at each resume).
jq -r '"\(.env_steps) \(.wall_s)"' "$run/metrics.jsonl" |
  awk '{ if ($2 < prev) off += prev; prev = $2; print $1, $2 + off }' > "$tmp/wall.dat"
jq -r 'select(.baseline == null) | "\(.env_steps) \(.pooled.sr // .sr)"' "$validation" \
  > "$tmp/val.dat"
# Each validation's wall-clock: that of the last metrics line at or before its step.
awk 'NR == FNR { s[NR] = $1; w[NR] = $2; n = NR; next }
     { t = 0; for (i = 1; i <= n && s[i] <= $1; ++i) t = w[i]; print $1 / 1e6, t / 60, $2 }' \
  "$tmp/wall.dat" "$tmp/val.dat" > "$tmp/curve.dat"
{
  jq -r 'select(.baseline != null) | "\(.baseline)=\(.sr)"' "$validation"
  for b in "${extra[@]+"${extra[@]}"}"; do echo "$b"; done
} > "$tmp/baselines.txt"

encoder=$(awk '/^learner:/ { f = 1 } f && /^  encoder:/ { print $2; exit }' "$run/config.yaml" 2>/dev/null || true)
label="SAC (${encoder:-?} encoder)"
plot_baselines=""
while IFS='=' read -r name sr; do
  [ -n "$name" ] || continue
  plot_baselines+=", $sr with lines dashtype 2 lw 2 title '$name ($sr %)'"
done < "$tmp/baselines.txt"

gnuplot <<GP
set terminal pngcairo noenhanced size 1200,450 font ",11"
set output "$out"
set multiplot layout 1,2 title "$title: validation success rate"
set grid
set yrange [$yrange]
set xrange [0:*]
set ylabel "validation SR (%)"
set key bottom right
set xlabel "env steps (millions)"
plot "$tmp/curve.dat" using 1:3 with linespoints pt 7 ps 0.6 lw 2 title "$label"$plot_baselines
set xlabel "wall-clock (minutes)"
plot "$tmp/curve.dat" using 2:3 with linespoints pt 7 ps 0.6 lw 2 title "$label"$plot_baselines
unset multiplot
GP
echo "wrote $out ($(wc -l < "$tmp/curve.dat") validations)"
