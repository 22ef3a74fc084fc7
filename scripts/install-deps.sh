#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs every Debian package strainflow needs to build, test and run.
# Idempotent: packages already present are skipped, so a warm machine pays
# only one dpkg query.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config
  clang clang-format clang-tidy
  libeigen3-dev
  libboost-dev libboost-filesystem-dev
  libyaml-cpp-dev libssl-dev
  cyclonedds-dev cyclonedds-tools
  libgtest-dev libgmock-dev libbenchmark-dev
  libmodbus-dev liburdfdom-dev
  nlohmann-json3-dev libzstd-dev liblz4-dev libhdf5-dev python3-h5py
  pybind11-dev python3-dev python3-numpy python3-pytest python3-matplotlib
  iproute2
  debootstrap lintian systemd procps
  libfastrtps-dev fastddsgen
  chromium prometheus python3-websockets
)
# The view page's libraries come from npm (plugins/view/web/package-lock.json):
# Debian's nodejs and npm unless the machine has its own.
command -v npm > /dev/null || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: missing packages: ${missing[*]}" >&2
  echo "install-deps: run as root (or: sudo apt-get install -y ${missing[*]})" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -q
apt-get install -y -q --no-install-recommends "${missing[@]}"
