#!/usr/bin/env bash
# Issue 23's Redis targets, before and after, in one run: tests/test_redis_faults
# (its own redis-server on a free loopback port) against the server of
# commit OLD (built by bench/worktree_build.sh) and against this build's,
# one after the other, then every figure line of both side by side:
#   200 jobs from one address: how many of 5 other clients' results stay;
#   Redis paused, then killed, in the middle of a 10000-point submission:
#   what the client got (and, in the checks, whether a half job stayed);
#   /healthz's worst latency while a worker submits 10000-point jobs;
#   6 graceful restarts of 3 replicas during a 10000-point job.
# The checks that fail on OLD are listed too: each is a defect of issue 23.
# Usage: bench/redis_faults.sh OLD [BUILD_DIR]   (BUILD_DIR default: build;
# OLD: a commit, or a build directory of it that has server/mecanum-server)
set -uo pipefail
cd "$(dirname "$0")/.."
old_rev=${1:?usage: redis_faults.sh OLD [BUILD_DIR]}
build=${2:-build}
if [ -x "$old_rev/server/mecanum-server" ]; then
  old_dir=$old_rev
else
  old_dir=$(bench/worktree_build.sh "$old_rev") || exit 1
fi
out=$(mktemp -d)
echo "# $(uptime)"
for side in old new; do
  bin=$build/server/mecanum-server
  [ $side = old ] && bin=$old_dir/server/mecanum-server
  "$build/tests/test_redis_faults" "$bin" >"$out/$side.log" 2>&1
  echo "# $side ($bin): $(tail -n 1 "$out/$side.log")"
done
echo "# $(uptime)"
for side in old new; do
  echo "== $side: figures"
  grep '^  [0-9A-Z]' "$out/$side.log"
  echo "== $side: failed checks"
  grep -o 'CHECK(.*) failed' "$out/$side.log" | sort | uniq -c
done
rm -rf "$out"
