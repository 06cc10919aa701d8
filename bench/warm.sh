#!/usr/bin/env bash
# Warm memory (issue 28): the commit before the warm caches and this one,
# built side by side from git worktrees (worktree_build.sh), then warm.py
# against both in one run: end-to-end time, MB/s and minor page faults per
# request for a 1001- and a 50001-sample Figure 4 simulate and a 50 x 50
# map.  Figures only.  Also prints the idle RSS of each after 12
# simultaneous 50001-sample requests.
# Usage: bench/warm.sh [REV_BEFORE [REV_AFTER]]   (default: 8920ba1~1 HEAD)
set -euo pipefail
cd "$(dirname "$0")/.."
a=$(git rev-parse --short "${1:-8920ba1~1}")
b=$(git rev-parse --short "${2:-HEAD}")
da=$(bench/worktree_build.sh "$a")
db=$(bench/worktree_build.sh "$b")
echo "# $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); THP: $(cat /sys/kernel/mm/transparent_hugepage/enabled)"
/usr/bin/python3 bench/warm.py "$da/server/mecanum-server" "$db/server/mecanum-server" "$a" "$b"

idle_rss() { # server binary -> RSS (MB) once idle after 12 simultaneous 50001-sample requests
  local tmp pid port body
  tmp=$(mktemp -d)
  "$1" --port 0 --port-file "$tmp/port" --quiet 2>/dev/null &
  pid=$!
  for _ in $(seq 100); do [ -s "$tmp/port" ] && break; sleep 0.05; done
  port=$(cat "$tmp/port")
  body='{"model":"exact","torques":{"type":"constant","values":[0.05,0.25,-0.05,0.2]},"t_end":10,"samples":50001}'
  for _ in $(seq 12); do
    curl -s -o /dev/null -H 'Content-Type: application/json' -d "$body" "http://127.0.0.1:$port/api/v1/simulate" &
  done
  wait $(jobs -p | grep -v "^$pid$") 2>/dev/null || true
  sleep 1
  awk '/VmRSS/ { printf "%.0f", $2 / 1024 }' "/proc/$pid/status"
  kill "$pid"; wait "$pid" 2>/dev/null || true
  rm -rf "$tmp"
}
echo "# idle RSS after 12 simultaneous 50001-sample requests (default flags): $a $(idle_rss "$da/server/mecanum-server") MB, $b $(idle_rss "$db/server/mecanum-server") MB"
