#!/usr/bin/env bash
# Builds vdtm and runs every test: the Release suite, the same suite under AddressSanitizer +
# UndefinedBehaviorSanitizer, and each libFuzzer target for a bounded time.
#   VDTM_TEST_QUICK=1   Release suite only (for a fast local loop)
#   VDTM_FUZZ_SECONDS   seconds per fuzz target (default 20)
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)
export QT_QPA_PLATFORM=offscreen  # colmap runs headless in the integration tests

echo "== Release build and tests"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$jobs"
ctest --test-dir build --output-on-failure -j"$jobs" --timeout 1500

if [ "${VDTM_TEST_QUICK:-0}" = "1" ]; then
  exit 0
fi

echo "== Sanitizer build (ASan + UBSan) and tests"
# -O1 (what the sanitizers' own docs advise): under instrumentation -O2 compiles Ceres' autodiff
# code 2.3x slower (src/refine/refine.cc: 360 s vs 155 s on a loaded 2-core machine); -g1 keeps
# the file:line of every frame in a report at a fraction of full debug info's link time.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DVDTM_SANITIZE=ON -DVDTM_BUILD_BENCHMARKS=OFF
cmake --build build-asan -j"$jobs"
# Tests labelled `slow` (real COLMAP runs, whole-capture renders) are covered by the Release run.
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  LSAN_OPTIONS="suppressions=$PWD/tests/lsan_suppressions.txt" \
  ctest --test-dir build-asan --output-on-failure -j"$jobs" -LE slow --timeout 1500

echo "== Fuzz targets (clang, libFuzzer)"
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DVDTM_FUZZ=ON -DVDTM_BUILD_TESTS=OFF \
  -DVDTM_BUILD_BENCHMARKS=OFF -DVDTM_FUZZ_SECONDS="${VDTM_FUZZ_SECONDS:-20}"
cmake --build build-fuzz --target fuzzers -j"$jobs"
ctest --test-dir build-fuzz --output-on-failure -L fuzz
