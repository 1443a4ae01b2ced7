#!/usr/bin/env bash
# Sets up (packages, build), checks the C++ formatting (scripts/format.sh) and runs the whole
# default test suite (labels unit + integration;
# the `slow` label is excluded: run it with `ctest --preset slow`).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh release
bash scripts/format.sh --check
export OPENBLAS_NUM_THREADS=1
ctest --preset release -j "$(nproc)" "$@"
