#!/usr/bin/env bash
# The whole test suite: install, build, run every test (GoogleTest and Python, through ctest), then
# the same suite under AddressSanitizer + UndefinedBehaviorSanitizer, then the scene-loading fuzzer.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
(cd build && ctest --output-on-failure -j2 --timeout 900)
scripts/sanitize.sh
scripts/fuzz.sh 60
