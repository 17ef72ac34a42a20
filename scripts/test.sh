#!/usr/bin/env bash
# Installs the dependencies, configures, builds and runs every test (ctest).
#   scripts/test.sh            Release build in build/ (what CI runs), all tests
#   DEMD_ASAN=1 scripts/test.sh  also builds build-asan/ with ASan+UBSan and runs the tests there
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
bash scripts/setup.sh
jobs=$(nproc 2>/dev/null || echo 2)

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$jobs"
(cd build && ctest --output-on-failure -j"$jobs" --timeout 900)

if [ "${DEMD_ASAN:-0}" = "1" ]; then
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDEMD_SANITIZE=ON
  cmake --build build-asan -j"$jobs"
  (cd build-asan && ASAN_OPTIONS=detect_leaks=1 ctest --output-on-failure -j"$jobs" --timeout 1800)
fi
