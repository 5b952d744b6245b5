#!/usr/bin/env bash
# Builds vigil and runs every test (GoogleTest suites registered with CTest).
# This is the README's test command; .ci/run calls exactly this.
set -euo pipefail
cd "$(dirname "$0")/.."

bash deploy/build.sh
cd build
ctest --output-on-failure -j "${VIGIL_JOBS:-$(nproc)}" --timeout 300
