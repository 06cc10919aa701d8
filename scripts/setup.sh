#!/usr/bin/env bash
# Installs what the build (and with `test`, the tests) need on Debian 12,
# skipping whatever is already there: Debian packages with apt-get, the
# page's and the browser tests' npm packages with `npm ci` from their
# lockfiles.  Never downloads a browser: the tests use Debian's chromium.
# Usage: scripts/setup.sh [build|test|hardening]
set -euo pipefail
cd "$(dirname "$0")/.."
what=${1:-build}
pkgs=(gcc make cmake pkg-config libsundials-dev libcjson-dev libmicrohttpd-dev)
if [ "$what" = test ] || [ "$what" = hardening ]; then
  pkgs+=(libcurl4-openssl-dev curl chromium)
fi
if [ "$what" = hardening ]; then
  pkgs+=(clang libclang-rt-14-dev)
fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
command -v npm >/dev/null || missing+=(nodejs npm)
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  sudo=""
  [ "$(id -u)" = 0 ] || sudo=sudo
  # libsundials-dev recommends MPI/PETSc stacks we do not use.
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
# npm ci only when the lockfile changed since the last install
npm_ci() {
  local dir=$1 stamp=$1/node_modules/.lock-stamp
  if [ ! -f "$stamp" ] || ! cmp -s "$dir/package-lock.json" "$stamp"; then
    (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error)
    cp "$dir/package-lock.json" "$stamp"
  fi
}
npm_ci static
if [ "$what" != build ]; then
  npm_ci tests/browser
fi
