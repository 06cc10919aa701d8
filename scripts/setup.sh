#!/usr/bin/env bash
# Installs the Debian 12 packages the build and tests need, if any is missing.
# Usage: scripts/setup.sh [build|test]   (test adds the test-only packages)
set -euo pipefail
what=${1:-build}
pkgs=(gcc make cmake pkg-config libsundials-dev libcjson-dev libmicrohttpd-dev)
if [ "$what" = test ]; then
  pkgs+=(libcurl4-openssl-dev curl)
fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  sudo=""
  [ "$(id -u)" = 0 ] || sudo=sudo
  # libsundials-dev recommends MPI/PETSc stacks we do not use.
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
