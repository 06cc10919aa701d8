#!/usr/bin/env bash
# Runs every benchmark on a Release build and prints the figures (no
# assertions).  Needs wrk and python3-scipy (Debian): installs them if missing.
# Usage: bench/run.sh [seconds-per-wrk-run]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh build
for p in wrk python3-scipy; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' ||
    { apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends wrk python3-scipy; break; }
done
BUILD_DIR=build-release scripts/build.sh -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF
echo "## machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo "## 1. solve (work against precision)"; build-release/bench/bench_solve
echo "## 2. encode"; build-release/bench/bench_format; build-release/bench/bench_encode
echo "## 3. serve"; bash bench/serve.sh build-release "${1:-5}" 2>/dev/null
echo "## 4. peer (SciPy)"
tmp=$(mktemp -d)
build-release/server/mecanum-server --port 0 --port-file "$tmp/port" --quiet --workers 2 &
pid=$!
trap 'kill $pid 2>/dev/null; rm -rf "$tmp"' EXIT
for i in $(seq 100); do [ -s "$tmp/port" ] && break; sleep 0.05; done
/usr/bin/python3 bench/peer_scipy.py "$(cat "$tmp/port")"
kill $pid 2>/dev/null || true
echo "## 5. sweeps (50 x 50 map)"; bash bench/sweep.sh build-release 2>/dev/null
