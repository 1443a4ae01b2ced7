#!/usr/bin/env bash
# Sets up (packages, build) and runs the whole default test suite (labels unit + integration;
# the `slow` label is excluded: run it with `ctest --preset slow`).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh release
export OPENBLAS_NUM_THREADS=1
ctest --preset release -j "$(nproc)" "$@"
