#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# fuzz/run.sh [SECONDS] [TARGET...]: runs the fuzz targets longer than CI
# does (default 1800 s each, every fuzz/fuzz_*.cpp target, two at a time), from their corpora in
# build-fuzz/corpus (kept between runs) and fuzz/corpus. A crash is written
# to build-fuzz/long/TARGET-crash-*: fix it, then add the input to
# fuzz/corpus/TARGET/ so that CI runs it from then on.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-1800}
shift || true
all=$(ls fuzz/fuzz_*.cpp | sed 's|fuzz/fuzz_||; s|\.cpp$||')
targets=${*:-$all}
STRAINFLOW_TEST_CONFIGS=fuzz STRAINFLOW_FUZZ_SECONDS=1 bash scripts/test.sh > /dev/null
mkdir -p build-fuzz/long
run() {
  mkdir -p "build-fuzz/corpus/$1"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 build-fuzz/bin/fuzz_"$1" -max_total_time="$seconds" -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="build-fuzz/long/$1-" "build-fuzz/corpus/$1" "fuzz/corpus/$1" \
    > "build-fuzz/long/$1.log" 2>&1 && echo "$1: no finding in $seconds s" || echo "$1: FINDING, see build-fuzz/long/$1.log"
}
set -- $targets
while [ $# -gt 0 ]; do
  run "$1" &
  if [ $# -gt 1 ]; then run "$2" & shift; fi
  shift
  wait
done
