#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The Debian package: builds build/ (Release, prefix /usr) and packs it with
# CPack's DEB generator into build/package/strainflow_VERSION-1_ARCH.deb.
# Install it with: apt-get install ./build/package/strainflow_*.deb
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh build
prefix=$(sed -n 's/^CMAKE_INSTALL_PREFIX:PATH=//p' build/CMakeCache.txt)
if [ "$prefix" != /usr ]; then
  echo "package: build/ was configured with prefix $prefix; reconfiguring with /usr (the package's paths)" >&2
  cmake build -DCMAKE_INSTALL_PREFIX=/usr > /dev/null
  cmake --build build -j2
fi
(cd build && cpack -G DEB -B package)
ls -1 build/package/*.deb
