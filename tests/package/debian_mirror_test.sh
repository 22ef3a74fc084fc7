#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# debian_mirror.sh on the apt layouts a lab's Debian 12 may have: deb822
# sources only (a fresh install), sources.list only (debootstrap, or an
# upgrade from Debian 11; before, the package test ended there with no
# message), both, and neither.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
expect() {
  local name=$1 want=$2 got
  got=$(bash "$here/debian_mirror.sh" "$work/$name" 2> "$work/$name.err") || { echo "FAIL: $name: exit $?" >&2; failures=$((failures + 1)); return; }
  if [ "$got" != "$want" ]; then
    echo "FAIL: $name: '$got', expected '$want' ($(cat "$work/$name.err"))" >&2
    failures=$((failures + 1))
  else
    echo "ok   $name: $got ($(cat "$work/$name.err"))"
  fi
}
mkdir -p "$work"/{deb822,legacy,both,neither}/etc/apt/sources.list.d
printf 'Types: deb\nURIs: http://mirror.example/debian\nSuites: bookworm bookworm-updates\nComponents: main\n' \
  > "$work/deb822/etc/apt/sources.list.d/debian.sources"
printf '# made by debootstrap\ndeb [arch=amd64] http://ftp.example/debian bookworm main\ndeb http://security.example bookworm-security main\n' \
  > "$work/legacy/etc/apt/sources.list"
cp "$work/deb822/etc/apt/sources.list.d/debian.sources" "$work/both/etc/apt/sources.list.d/"
cp "$work/legacy/etc/apt/sources.list" "$work/both/etc/apt/"
expect deb822 http://mirror.example/debian
expect legacy http://ftp.example/debian
expect both http://mirror.example/debian
expect neither http://deb.debian.org/debian
[ "$failures" -eq 0 ] || exit 1
echo "4 passed, 0 failed"
