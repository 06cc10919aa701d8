#!/usr/bin/env bash
# Fails when a C function of model/, api/, server/ or cli/ is longer than
# MAX lines (default 80), counting from its opening brace to its closing
# one.  The code's style puts a function's braces alone in column 0, which
# nothing else does, so those lines delimit the bodies.  Prints each one
# over the limit as file:line name (lines).  --self-test checks that a
# 90-line function is found and an 80-line one is not.
# Usage: check_function_length.sh SOURCE_ROOT [MAX]
set -euo pipefail
scan() { # files... -> offending functions
  awk -v max="$MAX" '
    FNR == 1 { inside = 0 }
    /^\{[ \t]*$/ { inside = 1; start = FNR; name = prev; next }
    /^\}/ && inside { n = FNR - start + 1; if (n > max) printf "%s:%d %s (%d lines)\n", FILENAME, start, name, n; inside = 0 }
    { prev = $0 }' "$@"
}
if [ "${1:-}" = --self-test ]; then
  MAX=80 tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  body() { printf 'static int %s(void)\n{\n' "$1"; for _ in $(seq "$2"); do echo '    x++;'; done; printf '}\n'; }
  { body long 88; body fits 78; } >"$tmp/t.c" # 88 + 2 braces = 90 lines; 78 + 2 = 80
  out=$(scan "$tmp/t.c")
  [ "$(echo "$out" | grep -c 'long')" = 1 ] && ! echo "$out" | grep -q fits \
    || { echo "self-test failed: got '$out'"; exit 1; }
  echo "self-test: a 90-line function is reported, an 80-line one is not"
  exit 0
fi
root=${1:?usage: check_function_length.sh SOURCE_ROOT [MAX]}
MAX=${2:-80}
mapfile -t files < <(cd "$root" && find model api server cli -name '*.c' | sort)
out=$(cd "$root" && scan "${files[@]}")
if [ -n "$out" ]; then
  echo "functions over $MAX lines:"
  echo "$out"
  exit 1
fi
echo "${#files[@]} C files: no function over $MAX lines"
