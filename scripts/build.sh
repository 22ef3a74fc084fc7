#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# scripts/build.sh [DIR] [extra cmake args...]: configure (once) and build.
# Incremental and ccache-friendly: rerunning only rebuilds what changed.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build}
shift || true
bash scripts/install-deps.sh
if [ ! -f "$dir/build.ninja" ]; then
  # Prefix /usr: the paths compiled in (the plugin folder) are the Debian
  # package's (scripts/package.sh packs this build). No tests or
  # benchmarks: their packages are the tests' (scripts/test.sh turns them
  # on in this folder).
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=/usr -DSTRAINFLOW_BUILD_TESTS=OFF \
    -DSTRAINFLOW_BUILD_BENCHMARKS=OFF "$@"
fi
cmake --build "$dir" -j2
