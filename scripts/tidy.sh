#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# scripts/tidy.sh BUILD_DIR: the house rules a compiler does not check, on
# the product's sources (not tests, fuzzing or benchmarks):
#   no source file over 600 lines;
#   clang-tidy's checks of .clang-tidy (no function over 100 lines, no
#   mutable globals, the bugprone and performance checks listed there),
#   with BUILD_DIR's compile_commands.json;
#   pyflakes on every Python file (tests and examples too: an unused import
#   or a name never bound). Any finding fails.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:?usage: scripts/tidy.sh BUILD_DIR}
[ -f "$build/compile_commands.json" ] || { echo "tidy: $build/compile_commands.json: configure $build first" >&2; exit 1; }
command -v clang-tidy > /dev/null || { echo "tidy: clang-tidy is not installed (Debian package clang-tidy)" >&2; exit 1; }
product() { git ls-files "$@" | grep -v -E '(^|/)tests?/|^fuzz/|^benchmarks/|^examples/'; }

long=()
while read -r n f; do
  [ "$f" = total ] || [ "$n" -le 600 ] || long+=("$f ($n lines)")
done < <(product '*.cpp' '*.hpp' '*.h' '*.py' '*.js' | xargs wc -l)
if [ ${#long[@]} -gt 0 ]; then
  echo "tidy: source files over 600 lines (split them by concern):" >&2
  printf '  %s\n' "${long[@]}" >&2
  exit 1
fi

# Debian's python3 (its python3-pyflakes), whatever python3 is first on PATH.
/usr/bin/python3 -m pyflakes --version > /dev/null 2>&1 ||
  { echo "tidy: pyflakes is not installed (Debian package python3-pyflakes)" >&2; exit 1; }
if ! git ls-files '*.py' | xargs /usr/bin/python3 -m pyflakes >&2; then
  echo "tidy: pyflakes found the above in the Python files" >&2
  exit 1
fi

mapfile -t files < <(product '*.cpp')
log=$(mktemp)
trap 'rm -f "$log"' EXIT
# Two at a time (the machine's cores). The build's flags are GCC's: clang
# does not know some (-Wno-restrict, -fno-fat-lto-objects, sf_chain's
# --param=inline-unit-growth), which under -Werror would be errors of their
# own, so they are not warned of.
gcc_only=(--extra-arg=-Wno-unknown-warning-option --extra-arg=-Wno-ignored-optimization-argument
  --extra-arg=-Wno-unused-command-line-argument)
if ! printf '%s\n' "${files[@]}" | xargs -P2 -n4 clang-tidy -p "$build" --quiet "${gcc_only[@]}" > "$log" 2>&1; then
  grep -E 'warning:|error:' "$log" | sort -u >&2 || cat "$log" >&2
  echo "tidy: clang-tidy found the above (.clang-tidy says why each check is kept)" >&2
  exit 1
fi
echo "tidy: ${#files[@]} files clean, none over 600 lines; the Python files pyflakes-clean"
