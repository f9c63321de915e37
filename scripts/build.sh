#!/usr/bin/env bash
# Installs the dependencies (when missing) and builds cryoatlas in build/ (Release, Ninja).
# Usage: bash scripts/build.sh [extra cmake -D options]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE="${CRYOATLAS_BUILD_TYPE:-Release}" "$@" >/dev/null
cmake --build build -j "${CRYOATLAS_JOBS:-$(nproc)}"
