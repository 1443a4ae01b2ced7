#!/usr/bin/env bash
# Carries a one-machine (SQLite) sweep's study from one machine to the next when the sweep
# folder does not survive (a scratch disk, this project's sessions): `save` snapshots the live
# study into the sweep's record folder (SQLite's online backup: consistent while the sweep
# runs), to be committed; `restore` puts the snapshot back as the study of a new sweep folder.
# The same `socnav sweep` command then goes on: finished and pruned trials are kept; trials that
# were running start again from scratch (their checkpoints stayed behind), none counted twice.
#
#   bash experiments/sweeps/carry.sh save    runs/sweeps/rrl-memory-lr-ratio experiments/sweeps/rrl-memory-lr-ratio
#   bash experiments/sweeps/carry.sh restore runs/sweeps/rrl-memory-lr-ratio experiments/sweeps/rrl-memory-lr-ratio
set -euo pipefail
usage() { echo "usage: carry.sh save|restore SWEEP_DIR RECORD_DIR" >&2; exit 2; }
(($# == 3)) || usage
action="$1" live="$2/study.db" snapshot="$3/study.db"
copy() {  # from to: an online backup, written to a temp file and renamed
  /usr/bin/python3 - "$1" "$2" <<'PY'
import os, sqlite3, sys, tempfile
src, dst = sys.argv[1], sys.argv[2]
fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(dst)), prefix=".tmp-")
os.close(fd)
with sqlite3.connect(src) as s, sqlite3.connect(tmp) as d:
    s.backup(d)
os.chmod(tmp, 0o644)
os.replace(tmp, dst)
PY
}
case "$action" in
  save)
    [ -f "$live" ] || { echo "carry.sh: $live: no such study" >&2; exit 2; }
    mkdir -p "$3"
    copy "$live" "$snapshot"
    echo "carry.sh: $live -> $snapshot" ;;
  restore)
    [ -f "$snapshot" ] || { echo "carry.sh: $snapshot: no such snapshot" >&2; exit 2; }
    [ ! -f "$live" ] || { echo "carry.sh: $live exists; not overwritten" >&2; exit 2; }
    mkdir -p "$2"
    copy "$snapshot" "$live"
    echo "carry.sh: $snapshot -> $live" ;;
  *) usage ;;
esac
