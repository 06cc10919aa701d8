#!/usr/bin/env bash
# The second test stage (CI runs it after scripts/test.sh):
#   1. every test under ASan+UBSan (clang); LeakSanitizer checks the server
#      at exit after the thousands of requests of test_hardening;
#   2. the admission, pool, budget, warm-cache, fair-queue, server, sweep,
#      scheduling, queue-place, estimates, strict-HTTP, many-address,
#      live-session and Redis tests under TSan;
#   3. each libFuzzer target for FUZZ_SECONDS (default 60) from the seed
#      corpus, after replaying tests/fuzz/regressions/.
# Longer fuzzing: FUZZ_SECONDS=3600 scripts/test-hardening.sh, or run
# build-fuzz/tests/fuzz/fuzz_handler CORPUS_DIR -max_len=4096 yourself.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh hardening
jobs=$(nproc)
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1

echo "== ASan+UBSan: all tests"
BUILD_DIR=build-asan scripts/build.sh -DCMAKE_C_COMPILER=clang -DMECANUM_SANITIZE=address
ctest --test-dir build-asan --output-on-failure -j"$jobs"

echo "== TSan: admission, pool, budget, warm memory, fair queue, server, sweeps, scheduling, queue place, estimates, strict HTTP, many addresses, live sessions, Redis"
BUILD_DIR=build-tsan scripts/build.sh -DCMAKE_C_COMPILER=clang -DMECANUM_SANITIZE=thread
TSAN_OPTIONS=halt_on_error=1 ctest --test-dir build-tsan --output-on-failure -R 'test_admission|test_pool|test_budget|test_warm|test_fair_queue|test_server|test_sweeps|test_sched|test_queue_place|test_estimates|test_strict_http|test_crowd|test_live|test_redis'

echo "== fuzzing, ${FUZZ_SECONDS:-60} s per target"
BUILD_DIR=build-fuzz scripts/build.sh -DCMAKE_C_COMPILER=clang -DMECANUM_SANITIZE=address -DMECANUM_FUZZ=ON -DBUILD_TESTING=OFF
for t in fuzz_decode fuzz_handler; do
  corpus=$(mktemp -d)
  scripts/make-seed-corpus.sh "$corpus" >/dev/null
  build-fuzz/tests/fuzz/$t tests/fuzz/regressions/* # replay: must not crash
  build-fuzz/tests/fuzz/$t "$corpus" -max_total_time="${FUZZ_SECONDS:-60}" -max_len=4096 -timeout=10 \
    -print_final_stats=1 2>&1 | grep -E '^(#|stat::number_of_executed_units|stat::peak_rss|Done)' | tail -3
  rm -rf "$corpus"
done
echo "hardening stage: passed"
