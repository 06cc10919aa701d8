#!/usr/bin/env bash
# ctest entry for the browser tests: node's test runner over every *.test.mjs
# (each file in its own process, with its own server and browser: harness.mjs).
# Needs Debian's chromium and the npm packages that scripts/setup.sh installs.
# Without them it SKIPS (exit 77, ctest's SKIP_RETURN_CODE) and says why,
# unless MECANUM_REQUIRE_BROWSER=1 (CI), where a skip is a failure.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
skip() {
  if [ "${MECANUM_REQUIRE_BROWSER:-0}" = 1 ]; then
    echo "browser tests: FAIL (MECANUM_REQUIRE_BROWSER=1): $*" >&2
    exit 1
  fi
  echo "browser tests: SKIPPED: $*" >&2
  exit 77
}
[ -x /usr/bin/chromium ] || skip "/usr/bin/chromium missing (scripts/setup.sh test installs it)"
command -v node >/dev/null || skip "node missing (scripts/setup.sh test installs it)"
[ -d "$here/node_modules/playwright-core" ] || skip "tests/browser/node_modules missing (scripts/setup.sh test runs npm ci)"
[ -f "$2/node_modules/plotly.js-cartesian-dist-min/plotly-cartesian.min.js" ] || skip "static/node_modules missing (scripts/setup.sh runs npm ci in static/)"
export MECANUM_SERVER=$1 MECANUM_STATIC=$2 ARTIFACT_DIR=$3
cd "$here"
exec node --test --test-reporter=spec ./*.test.mjs
