#!/usr/bin/env bash
# ctest entry for the OpenAPI checks (issue 26): `lint` (Spectral + Redocly
# on api/openapi.json), `contract` (the server's replies through Prism's
# validating proxy), each with --self-test (a seeded defect must be found).
# Needs node and the npm packages that scripts/setup.sh test installs here
# (npm ci from package-lock.json).  Without them it SKIPS (exit 77) and
# says why, unless MECANUM_REQUIRE_CONTRACT=1 (CI), where a skip fails.
# Usage: run.sh lint|contract SOURCE_ROOT [SERVER_BINARY] [--self-test]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
skip() {
  if [ "${MECANUM_REQUIRE_CONTRACT:-0}" = 1 ]; then
    echo "openapi $1: FAIL (MECANUM_REQUIRE_CONTRACT=1): $2" >&2
    exit 1
  fi
  echo "openapi $1: SKIPPED: $2" >&2
  exit 77
}
what=$1 root=$2
shift 2
command -v node >/dev/null || skip "$what" "node missing (scripts/setup.sh test installs it)"
for tool in spectral redocly prism; do
  [ -x "$here/node_modules/.bin/$tool" ] || skip "$what" "tests/contract/node_modules missing (scripts/setup.sh test runs npm ci there)"
done
case $what in
  lint) exec node "$here/lint.mjs" "$root" "$@" ;;
  contract) exec node "$here/contract.mjs" "$1" "$root" "${@:2}" ;;
  *) echo "usage: run.sh lint|contract SOURCE_ROOT [SERVER_BINARY] [--self-test]" >&2; exit 2 ;;
esac
