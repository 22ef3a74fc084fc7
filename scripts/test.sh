#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The whole test suite, in four CTest configurations, each its own build
# folder (all incremental):
#   build/       Release: the house rules (scripts/tidy.sh), every test, then
#                the template driver and the template sink built out of tree
#                against the installed package, with their tests
#   build-tsan/  ThreadSanitizer: the lock-free queue, the engine, the view's
#                hand-off to its server and the serial driver's counters
#                (label tsan)
#   build-asan/  AddressSanitizer + UBSan (less alignment and null): every test
#                but those labelled long
#   build-fuzz/  clang's libFuzzer (with ASan + UBSan): each fuzz target from
#                its committed corpus for STRAINFLOW_FUZZ_SECONDS (default 10)
# `bash scripts/test.sh tsan asan` (or STRAINFLOW_TEST_CONFIGS="tsan asan")
# limits which run.
set -euo pipefail
cd "$(dirname "$0")/.."
configs=${*:-${STRAINFLOW_TEST_CONFIGS:-release tsan asan fuzz}}
bash scripts/install-deps.sh --test
bash scripts/format.sh --check  # one format (.clang-format), before any build
export CTEST_OUTPUT_ON_FAILURE=1
# Every configuration builds with warnings as errors: the first
# configuration of a folder gets its arguments, an existing folder (the
# demo's build/, say) is switched to -Werror.
configure() {
  local dir=$1
  shift
  if [ -f "$dir/build.ninja" ]; then
    cmake -S . -B "$dir" -DSTRAINFLOW_WERROR=ON > /dev/null
  else
    cmake -S . -B "$dir" -G Ninja -DSTRAINFLOW_WERROR=ON "$@"
  fi
}
for c in $configs; do
  echo "=== strainflow tests: $c (at ${SECONDS} s)"
  case "$c" in
    release)
      configure build -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=/usr  # as scripts/build.sh does
      # The demo's build/ has no tests or benchmarks: this one needs them.
      cmake -S . -B build -DSTRAINFLOW_BUILD_TESTS=ON -DSTRAINFLOW_BUILD_BENCHMARKS=ON > /dev/null
      bash scripts/build.sh build
      bash scripts/tidy.sh build  # no file over 600 lines, and .clang-tidy's checks (functions, globals, ...)
      cmake --build build -j2 --target strainflow_test_deps  # test-only npm packages
      ctest --test-dir build -j2 --timeout 600
      # The SDK as a user gets it: install, then build the template driver
      # out of tree against the installed package and run its conformance test.
      rm -rf build/stage build/template-out-of-tree
      cmake --install build --prefix build/stage > /dev/null
      cmake -S daq_drivers/template -B build/template-out-of-tree -G Ninja -DCMAKE_PREFIX_PATH="$PWD/build/stage" > /dev/null
      cmake --build build/template-out-of-tree -j2
      ctest --test-dir build/template-out-of-tree --timeout 120
      rm -rf build/template-sink-out-of-tree  # and the sink to copy
      cmake -S plugins/template_sink -B build/template-sink-out-of-tree -G Ninja -DCMAKE_PREFIX_PATH="$PWD/build/stage" > /dev/null
      cmake --build build/template-sink-out-of-tree -j2
      ctest --test-dir build/template-sink-out-of-tree --timeout 120
      ;;
    tsan)
      configure build-tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTRAINFLOW_SANITIZER=thread -DSTRAINFLOW_BUILD_BENCHMARKS=OFF
      cmake --build build-tsan -j2 --target test_queue test_engine test_view_server test_serial_threads
      TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" ctest --test-dir build-tsan -L tsan -j2 --timeout 900
      ;;
    asan)
      configure build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTRAINFLOW_SANITIZER=address -DSTRAINFLOW_BUILD_BENCHMARKS=OFF
      cmake --build build-asan -j2
      cmake --build build-asan -j2 --target strainflow_test_deps
      ASAN_OPTIONS="detect_leaks=1:abort_on_error=1" UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
        ctest --test-dir build-asan -j2 --timeout 900 -LE long
      ;;
    fuzz)
      CC=clang CXX=clang++ configure build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTRAINFLOW_FUZZ=ON \
        -DSTRAINFLOW_BUILD_TESTS=OFF -DSTRAINFLOW_BUILD_BENCHMARKS=OFF
      cmake -S . -B build-fuzz -DSTRAINFLOW_FUZZ_SECONDS="${STRAINFLOW_FUZZ_SECONDS:-10}" > /dev/null
      cmake --build build-fuzz -j2 --target fuzzers
      ctest --test-dir build-fuzz -L fuzz --timeout 900
      ;;
    *) echo "unknown test configuration '$c' (release, tsan, asan, fuzz)" >&2; exit 2 ;;
  esac
done
echo "=== strainflow tests: all passed in ${SECONDS} s"
