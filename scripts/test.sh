#!/usr/bin/env bash
# The README's test command: install what is missing, build, run every test.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
PRESET="${TOONSTYLE_PRESET:-release}"
ctest --preset "$PRESET" -j "${TOONSTYLE_TEST_JOBS:-2}" "$@"
