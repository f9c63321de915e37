#!/usr/bin/env bash
# Install, build, and run the whole test suite (unit, integration, real-data and browser tests; the
# real-data tests skip with "skipped: no real data" when ../shared/data is absent).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j "${CRYOATLAS_JOBS:-$(nproc)}"
# The workbench in Debian's chromium, driven by Playwright (tests/browser, pinned in its lockfile;
# npm fetches it from the registry, no browser is downloaded).
(
    cd tests/browser
    PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error
    CRYOATLAS_BINARY="$PWD/../../build/bin/cryoatlas" npx playwright test
)
