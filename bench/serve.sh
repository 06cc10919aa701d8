#!/usr/bin/env bash
# Serve benchmark: requests/s and latency percentiles (ms) with wrk, closed
# loop (wrk waits for each reply, so these are service times under a fixed
# concurrency, not an open-loop arrival rate), for simulate at 501 and 5001
# samples, compare with three models, and GET /healthz (the transport floor),
# with 1 and 2 workers.  Usage: bench/serve.sh BUILD_DIR [seconds]
set -euo pipefail
build=${1:-build-release}
secs=${2:-5}
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'kill $pid 2>/dev/null || true; rm -rf "$tmp"' EXIT
body() { # samples models
  printf '{"models":%s,"torques":{"type":"constant","values":[0.05,0.25,-0.05,0.2]},"t_end":10,"samples":%s}' "$2" "$1"
}
printf '{"model":"exact","torques":{"type":"constant","values":[0.05,0.25,-0.05,0.2]},"t_end":10,"samples":501}' > "$tmp/s501"
printf '{"model":"exact","torques":{"type":"constant","values":[0.05,0.25,-0.05,0.2]},"t_end":10,"samples":5001}' > "$tmp/s5001"
body 501 '["exact","approximate","approximate_nonholonomic"]' > "$tmp/c501"
echo "# $(nproc) cores; wrk 1 thread; server and wrk share the machine"
printf '%-8s %-26s %5s %9s %8s %8s %8s %8s %s\n' workers case conns req/s p50 p90 p99 p99.9 errors
for workers in 1 2; do
  "$build"/server/mecanum-server --port 0 --port-file "$tmp/port" --workers "$workers" --queue 64 --quiet &
  pid=$!
  for i in $(seq 100); do [ -s "$tmp/port" ] && break; sleep 0.05; done
  port=$(cat "$tmp/port")
  for c in "simulate 501:s501:2" "simulate 501, half load:s501:0.5" "simulate 5001:s5001:2" \
           "compare 3 models 501:c501:2" "healthz (floor):-:2"; do
    name=${c%%:*} rest=${c#*:} file=${rest%%:*} per=${rest##*:}
    conns=$(awk -v w="$workers" -v p="$per" 'BEGIN { c = int(w * p); print c < 1 ? 1 : c }')
    if [ "$file" = - ]; then
      out=$(env -u BODY_FILE wrk -t1 -c"$conns" -d"${secs}s" -s "$here/post.lua" "http://127.0.0.1:$port/healthz")
    else
      out=$(BODY_FILE="$tmp/$file" wrk -t1 -c"$conns" -d"${secs}s" -s "$here/post.lua" \
        "http://127.0.0.1:$port/api/v1/$([ "${file:0:1}" = c ] && echo compare || echo simulate)")
    fi
    line=$(printf '%s\n' "$out" | grep '^RESULT')
    rps=$(sed -n 's/.*rps=\([^ ]*\).*/\1/p' <<<"$line"); p50=$(sed -n 's/.*p50=\([^ ]*\).*/\1/p' <<<"$line")
    p90=$(sed -n 's/.*p90=\([^ ]*\).*/\1/p' <<<"$line"); p99=$(sed -n 's/.*p99=\([^ ]*\).*/\1/p' <<<"$line")
    p999=$(sed -n 's/.*p999=\([^ ]*\).*/\1/p' <<<"$line"); err=$(sed -n 's/.*non2xx=\([^ ]*\) errors=\([^ ]*\).*/\1+\2/p' <<<"$line")
    printf '%-8s %-26s %5s %9s %8s %8s %8s %8s %s\n' "$workers" "$name" "$conns" "$rps" "$p50" "$p90" "$p99" "$p999" "$err"
  done
  kill -TERM $pid; wait $pid || true
  rm -f "$tmp/port"
done
