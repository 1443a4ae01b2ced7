#!/usr/bin/env bash
# Installs every Debian package socnav needs (only those missing), then configures and builds
# into build/. Idempotent and quiet when everything is already in place.
#   scripts/setup.sh [release|debug|asan]     (default: release)
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"

packages=(
  build-essential cmake pkg-config git clang-format
  libeigen3-dev libomp-dev
  libtorch-dev libopenblas0-pthread
  libhdf5-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libpng-dev libgif-dev ffmpeg chromium
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-optuna python3-sklearn python3-matplotlib python3-pytest postgresql python3-psycopg2
  pybind11-dev python3-dev python3-numpy python3-torch
  libgloo-dev libgoogle-glog-dev libssl-dev slurm-wlm munge
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  sudo_cmd=(); [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq >/dev/null
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# Configure once, then build; the log is shown only when something fails.
dir=build; [ "$preset" = release ] || dir="build-$preset"
mkdir -p "$dir"
log="$dir/setup.log"
if [ ! -f "$dir/CMakeCache.txt" ]; then
  cmake --preset "$preset" >"$log" 2>&1 || { cat "$log" >&2; exit 1; }
fi
cmake --build --preset "$preset" -j "$(nproc)" >"$log" 2>&1 || { grep -E -A5 "error|Error" "$log" | head -80 >&2; exit 1; }

# `import socnav` from any directory with Debian's /usr/bin/python3: a .pth file in its
# dist-packages naming the release build's package folder (python/README.md).
pth=/usr/lib/python3/dist-packages/socnav.pth
if [ "$preset" = release ] && compgen -G "$dir/python/socnav/_core*.so" >/dev/null &&
   [ "$(cat "$pth" 2>/dev/null)" != "$PWD/$dir/python" ]; then
  sudo_cmd=(); [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  echo "$PWD/$dir/python" | "${sudo_cmd[@]}" tee "$pth" >/dev/null
fi
