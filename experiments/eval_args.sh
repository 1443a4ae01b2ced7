# Sourced by the experiments' eval.sh scripts: their shared options and set-up.
#   source "$(dirname "$0")/../eval_args.sh" "$@"
# sets root (the repository, made the working folder), socnav (--socnav BIN) and jobs (--jobs N).
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
socnav="$root/build/apps/socnav/socnav" jobs=1
while (($#)); do
  case "$1" in
    --socnav) socnav="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    *) echo "$(basename "$(dirname "$0")")/eval.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
cd "$root"
export OPENBLAS_NUM_THREADS=1

# One row of a script's list, "name:local:global" or "name:sac:CHECKPOINT:global", into the
# variables name, local (sac:CHECKPOINT for a policy) and global.
parse_row() {
  local rest
  IFS=: read -r name local rest <<<"$1"
  if [ "$local" = sac ]; then
    global="${rest##*:}" local="sac:${rest%:*}"
  else
    global="$rest"
  fi
}
