#!/usr/bin/env bash
# Installs what the build (and with `test`, the tests) need on Debian 12,
# skipping whatever is already there: Debian packages with apt-get, an
# optimised SUNDIALS built from Debian's source package (scripts/sundials.sh,
# cached per user), the page's, the browser tests' and the contract tests'
# npm packages with `npm ci` from their lockfiles.  Never downloads a browser: the tests use
# Debian's chromium.  Checks that node is new enough for the browser tests.
# Usage: scripts/setup.sh [build|test|hardening]
set -euo pipefail
cd "$(dirname "$0")/.."
what=${1:-build}
# dpkg-dev unpacks the SUNDIALS source package; libc6-dev is gcc's libc.
pkgs=(gcc libc6-dev make cmake pkg-config dpkg-dev libcjson-dev libmicrohttpd-dev zlib1g-dev ca-certificates)
pkgs+=(libhiredis-dev) # --redis (issue 16)
if [ "$what" = test ] || [ "$what" = hardening ]; then
  pkgs+=(libcurl4-openssl-dev curl chromium)
  pkgs+=(redis-server) # tests/test_redis.c starts its own
  pkgs+=(python3-yaml) # docker/k8s/check.py (docker/test.sh)
  # the Python client's tests and its example notebook (clients/python)
  pkgs+=(python3 python3-numpy python3-pandas python3-matplotlib jupyter-nbconvert python3-ipykernel)
fi
if [ "$what" = hardening ]; then
  pkgs+=(clang libclang-rt-14-dev)
fi
sudo=""
[ "$(id -u)" = 0 ] || sudo=sudo
apt_install() {
  echo "setup: installing $*" >&2
  $sudo apt-get update -q
  # --no-install-recommends: libsundials-dev recommends MPI/PETSc stacks
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "$@"
}
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
command -v npm >/dev/null || missing+=(nodejs npm)
[ ${#missing[@]} -eq 0 ] || apt_install "${missing[@]}"

# SUNDIALS: the optimised static build, else Debian's unoptimised package
if ! scripts/sundials.sh >/dev/null; then
  echo "setup: WARNING: could not build SUNDIALS from source; using Debian's libsundials-dev (2-3x slower solves)" >&2
  dpkg-query -W -f='${Status}' libsundials-dev 2>/dev/null | grep -q 'install ok installed' \
    || apt_install libsundials-dev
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
  # the browser tests' node: tests/browser/package.json "engines" (Debian 12 ships 18)
  need=$(sed -n 's/.*"node": *">=\([0-9]*\)".*/\1/p' tests/browser/package.json)
  have=$(node -p 'process.versions.node' 2>/dev/null || echo none)
  if [ "${have%%.*}" = none ] || [ "${have%%.*}" -lt "$need" ]; then
    echo "setup: the browser tests need Node.js $need or newer; $(command -v node || echo node) is $have" >&2
    exit 1
  fi
  npm_ci tests/browser
  npm_ci tests/contract # Spectral, Redocly, Prism: the OpenAPI lint and contract tests
fi
