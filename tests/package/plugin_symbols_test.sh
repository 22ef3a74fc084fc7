#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# plugin_symbols_test.sh PLUGIN_DIR: every plugin exports exactly its entry
# point, sf_get_plugin_descriptor (abi.h), and nothing of the code linked
# into it (before: 31 to 389 symbols each, harmless only because the host
# loads them RTLD_LOCAL).
set -euo pipefail
dir=$1
n=0 bad=0
for so in "$dir"/sf_*.so; do
  syms=$(nm -D --defined-only "$so" | awk '{print $NF}' | sort)
  n=$((n + 1))
  if [ "$syms" != "sf_get_plugin_descriptor" ]; then
    echo "FAIL: $(basename "$so") exports $(echo "$syms" | wc -l) symbols: $(echo "$syms" | head -5 | tr '\n' ' ')..." >&2
    bad=$((bad + 1))
  fi
done
[ "$n" -gt 0 ] || { echo "FAIL: no plugin in $dir" >&2; exit 1; }
[ "$bad" -eq 0 ] || exit 1
echo "$n plugins, each exporting sf_get_plugin_descriptor alone"
echo "$n passed, 0 failed"
