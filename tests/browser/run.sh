#!/usr/bin/env bash
# ctest entry for the browser tests: node's test runner over explorer.test.mjs.
# Needs Debian's chromium and the npm packages that scripts/setup.sh installs.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
[ -x /usr/bin/chromium ] || { echo "browser tests: /usr/bin/chromium missing (scripts/setup.sh test installs it)" >&2; exit 1; }
[ -d "$here/node_modules/playwright-core" ] || { echo "browser tests: run scripts/setup.sh test (npm ci)" >&2; exit 1; }
[ -f "$2/node_modules/plotly.js-dist-min/plotly.min.js" ] || { echo "browser tests: static/node_modules missing (npm ci in static/)" >&2; exit 1; }
export MECANUM_SERVER=$1 MECANUM_STATIC=$2 ARTIFACT_DIR=$3
cd "$here"
exec node --test --test-reporter=spec explorer.test.mjs
