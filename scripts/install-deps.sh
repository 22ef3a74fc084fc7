#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# scripts/install-deps.sh [--test]: installs the Debian packages strainflow
# needs to build and run (the demo's build: scripts/build.sh), and with
# --test also what only the tests use (scripts/test.sh): GoogleTest and
# Google Benchmark, clang for the format, tidy and fuzz checks (pyflakes
# for the Python's), the
# independent readers and peers (h5py, Fast DDS, chromium, prometheus,
# websockets), and the package and network tools.
# Idempotent: packages already present are skipped, so a warm machine pays
# only one dpkg query.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config
  libeigen3-dev
  libboost-dev libboost-filesystem-dev
  libyaml-cpp-dev libssl-dev
  cyclonedds-dev cyclonedds-tools
  libmodbus-dev liburdfdom-dev
  nlohmann-json3-dev libzstd-dev liblz4-dev libhdf5-dev zlib1g-dev libdeflate-dev
  pybind11-dev python3-dev python3-numpy python3-matplotlib
  procps
)
if [ "${1:-}" = "--test" ]; then
  packages+=(
    clang clang-format clang-tidy python3-pyflakes
    libgtest-dev libgmock-dev libbenchmark-dev
    python3-h5py python3-pytest python3-websockets python3-yaml
    iproute2 debootstrap lintian systemd
    libfastrtps-dev fastddsgen
    chromium prometheus
  )
elif [ -n "${1:-}" ]; then
  echo "install-deps: unknown argument '$1' (usage: install-deps.sh [--test])" >&2
  exit 2
fi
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
