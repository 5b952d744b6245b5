#!/usr/bin/env bash
# Builds vigil and runs every test (GoogleTest suites registered with CTest),
# then the suites under ASan+UBSan and TSan (tests/sanitizers/run.sh), then
# every fuzz target for 10 s (fuzz/run.sh).
# This is the README's test command; .ci/run calls exactly this.
set -euo pipefail
cd "$(dirname "$0")/.."

bash deploy/build.sh
# The browser tests' npm modules (tests/web/package-lock.json): `npm ci` only
# when the lockfile changed since the last install, so a warm run skips it.
lock_hash=$(sha256sum tests/web/package-lock.json | cut -d' ' -f1)
stamp=tests/web/node_modules/.vigil-lock-sha256
if [ "$(cat "$stamp" 2>/dev/null)" != "$lock_hash" ] || [ ! -d tests/web/node_modules/playwright-core ]; then
  (cd tests/web && npm ci --no-audit --no-fund)
  echo "$lock_hash" > "$stamp"
fi
(cd build && ctest --output-on-failure -j "${VIGIL_JOBS:-$(nproc)}" --timeout 300)
# The suites again under AddressSanitizer + UBSan (build-asan/) and under
# ThreadSanitizer (build-tsan/), one after the other; a report in any
# process fails the run (docs/DEVELOPERS.md, "Sanitizers"). CI runs the
# sets that fit its warm budget; VIGIL_SANITIZERS=all runs every suite,
# VIGIL_SANITIZERS=0 none.
case "${VIGIL_SANITIZERS:-ci}" in
  0) ;;
  all)
    bash tests/sanitizers/run.sh address --all
    bash tests/sanitizers/run.sh thread --all
    ;;
  *)
    bash tests/sanitizers/run.sh address
    bash tests/sanitizers/run.sh thread
    ;;
esac
# Every libFuzzer target for a short, bounded run from the committed corpus
# (clang build in build-fuzz/; docs/FUZZING.md). A finding fails CI.
bash fuzz/run.sh "${VIGIL_FUZZ_SECONDS:-10}"
