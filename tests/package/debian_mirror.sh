#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# debian_mirror.sh [ROOT]: the Debian mirror ROOT's apt uses (ROOT: / by
# default), for debootstrap to make a clean root from: the first URIs of
# the deb822 sources (Debian 12's fresh installs), else the first deb line
# of sources.list (debootstrap's roots, upgrades from Debian 11), else
# deb.debian.org. Either file may be missing: it is a fallback, not a
# failure. Prints the mirror, and on stderr which file it came from.
set -euo pipefail
root=${1:-}
deb822="$root/etc/apt/sources.list.d/debian.sources"
legacy="$root/etc/apt/sources.list"
mirror=""
if [ -r "$deb822" ]; then
  mirror=$(awk '/^URIs:/ {print $2; exit}' "$deb822")
  [ -z "$mirror" ] || echo "mirror from $deb822" >&2
fi
if [ -z "$mirror" ] && [ -r "$legacy" ]; then
  # "deb [options] URI suite components": the URI is the first field with "://".
  mirror=$(awk '$1 == "deb" {for (i = 2; i <= NF; i++) if ($i ~ /:\/\//) {print $i; exit}}' "$legacy")
  [ -z "$mirror" ] || echo "mirror from $legacy" >&2
fi
if [ -z "$mirror" ]; then
  mirror=http://deb.debian.org/debian
  echo "mirror: neither $deb822 nor $legacy names one; $mirror" >&2
fi
echo "$mirror"
