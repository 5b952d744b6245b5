#!/usr/bin/env bash
# Installs what the build needs, then configures and builds vigil in build/.
# Used by run.sh and test.sh; safe to run again (CMake and ccache rebuild
# only what changed). Extra arguments are build targets (default: all).
set -euo pipefail
cd "$(dirname "$0")/.."

bash deploy/install-deps.sh

# ccache keys paths under the checkout's parent relative to it, so a clone
# in another folder (CI's, a second worktree) reuses this one's entries.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$(cd .. && pwd)}"

JOBS="${VIGIL_JOBS:-$(nproc)}"
# Warnings are errors here, as in CI; a hand-configured build defaults to off.
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DVIGIL_WERROR=ON >/dev/null
if [ $# -eq 0 ]; then
  cmake --build build -j "$JOBS"
else
  cmake --build build -j "$JOBS" --target "$@"
fi
