#!/usr/bin/env bash
# Builds commit REV (Release, no tests, no benchmarks) in a git worktree
# under build-ab/ and prints the build directory; reuses both when they
# exist.  For the side-by-side benchmarks (ab.sh, warm.sh).
# Usage: bench/worktree_build.sh REV
set -euo pipefail
cd "$(dirname "$0")/.."
rev=$(git rev-parse --short "${1:?usage: worktree_build.sh REV}")
src=build-ab/src-$rev
[ -d "$src" ] || git worktree add --detach -q "$src" "$rev"
(cd "$src" && BUILD_DIR=build scripts/build.sh -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF \
   -DMECANUM_BENCH=OFF >/dev/null)
echo "$src/build"
