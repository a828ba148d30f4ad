#!/usr/bin/env bash
# The whole test suite: a normal build, the same suite under AddressSanitizer +
# UndefinedBehaviorSanitizer, and the pipeline tests under ThreadSanitizer.
# Build trees: build/ (RelWithDebInfo), build-asan/, build-tsan/. ccache makes reruns cheap.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)
export CCACHE_DIR="${CCACHE_DIR:-$HOME/.ccache}"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1"

step() { echo "== $* ==" >&2; }

step "build (RelWithDebInfo)"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j "$jobs"
step "clang-format check"
bash tools/format.sh --check
step "tests (RelWithDebInfo)"
ctest --test-dir build --output-on-failure -j "$jobs" --timeout 600

step "build (address,undefined sanitizers)"
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS="-O1" \
  -DAHRS_SANITIZE=address,undefined -DAHRS_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build-asan -j "$jobs"
step "tests (address,undefined sanitizers)"
ctest --test-dir build-asan --output-on-failure -j "$jobs" --timeout 900

step "build (thread sanitizer, pipeline tests)"
cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS="-O1" \
  -DAHRS_SANITIZE=thread -DAHRS_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build-tsan -j "$jobs"
step "tests (thread sanitizer, label pipeline)"
if ctest --test-dir build-tsan -N -L pipeline | grep -q "Total Tests: 0"; then
  echo "no pipeline tests yet" >&2
else
  ctest --test-dir build-tsan --output-on-failure -j "$jobs" --timeout 900 -L pipeline
fi
echo "== all test stages passed ==" >&2
