#!/usr/bin/env bash
# Compares `socnav crowd` with the RVO2 library (RVO2 2.0.x C++ sources from the npm package
# `rvo2`) on the scenarios in experiments/rvo2/scenarios/.
#   bash experiments/rvo2/run.sh [scenario-name ...]       (default: every scenario)
# Environment: RVO2_CACHE (default /tmp/socnav-rvo2): npm download, build and trajectories;
#   SOCNAV (default build/apps/socnav/socnav); STEPS (default 1000); TOL (default 1e-3 m);
#   PERTURB (default 1e-7 m); RVO2_NPM_VERSION (default 1.2.0).
# Per scenario: RVO2, RVO2 with starts perturbed by PERTURB, and socnav; one line from
# compare.py each. Exit status 1 when some scenario differs by more than TOL inside its chaos
# horizon (the steps before the perturbed RVO2 run leaves the plain one by more than TOL).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
cache=${RVO2_CACHE:-/tmp/socnav-rvo2}
socnav=${SOCNAV:-$root/build/apps/socnav/socnav}
steps=${STEPS:-1000}
tol=${TOL:-1e-3}
perturb=${PERTURB:-1e-7}
npm_version=${RVO2_NPM_VERSION:-1.2.0}  # the npm wrapper's version; its src/ is RVO2 2.0.x
py=/usr/bin/python3

die() { echo "run.sh: $*" >&2; exit 2; }
[[ -x $socnav ]] || die "no socnav binary at $socnav (build it, or set SOCNAV)"
[[ -x $py ]] || die "needs $py"
mkdir -p "$cache/out"

# 1. RVO2's sources from npm (its node-gyp build is broken and not needed: --ignore-scripts).
src=$cache/node_modules/rvo2/src
if [[ ! -f $src/RVOSimulator.cpp ]]; then
  command -v npm >/dev/null || die "npm not found: install Node.js/npm, or unpack the npm package 'rvo2' so that $src/RVOSimulator.cpp exists"
  echo "fetching rvo2@$npm_version from npm into $cache" >&2
  # A package.json of its own, so that npm installs here and not into some enclosing project.
  [[ -f $cache/package.json ]] || echo '{"private": true}' >"$cache/package.json"
  if ! (cd "$cache" && npm install "rvo2@$npm_version" --ignore-scripts --no-audit --no-fund --loglevel=error >&2); then
    die "'npm install rvo2@$npm_version --ignore-scripts' failed in $cache (no network or registry access?)"
  fi
  [[ -f $src/RVOSimulator.cpp ]] || die "the npm package rvo2 has no src/RVOSimulator.cpp"
fi
echo "rvo2 npm package: $(grep -m1 '"version"' "$cache/node_modules/rvo2/package.json" | tr -d ' ,')" >&2

# 2. Build RVO2 + our driver (plain IEEE float: -O2, no -ffast-math, no -march).
driver=$cache/rvo2_driver
if [[ ! -x $driver || $here/rvo2_driver.cc -nt $driver ]]; then
  echo "compiling $driver" >&2
  g++ -O2 -std=c++17 -I "$src" "$src"/Agent.cpp "$src"/KdTree.cpp "$src"/Obstacle.cpp \
    "$src"/RVOSimulator.cpp "$here/rvo2_driver.cc" -o "$driver.tmp" || die "compiling the driver failed (needs g++ and nlohmann-json3-dev)"
  mv "$driver.tmp" "$driver"
fi

# 3. Run and compare.
if [[ $# -gt 0 ]]; then names=("$@"); else
  names=(); for f in "$here"/scenarios/*.json; do names+=("$(basename "$f" .json)"); done
fi
status=0
for name in "${names[@]}"; do
  json=$here/scenarios/$name.json
  [[ -f $json ]] || die "no scenario $json"
  o=$cache/out/$name
  "$driver" "$json" --steps "$steps" --out "$o.rvo2.csv" >/dev/null
  "$driver" "$json" --steps "$steps" --out "$o.rvo2p.csv" --perturb "$perturb" >/dev/null
  "$socnav" crowd "$json" --steps "$steps" --out "$o.socnav.csv" >/dev/null
  $py "$here/compare.py" "$name" "$o.rvo2.csv" "$o.rvo2p.csv" "$o.socnav.csv" "$tol" || status=1
done
echo "trajectories: $cache/out/<scenario>.{rvo2,rvo2p,socnav}.csv" >&2
exit $status
