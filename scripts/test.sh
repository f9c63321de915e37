#!/usr/bin/env bash
# Install, build, and run the whole test suite (unit, integration and real-data tests; the
# real-data tests skip with "skipped: no real data" when ../shared/data is absent).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j "${CRYOATLAS_JOBS:-$(nproc)}"
