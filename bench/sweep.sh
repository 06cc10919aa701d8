#!/usr/bin/env bash
# Sweep benchmark (issue 8): a 50 x 50 divergence map, t_end 5 s, exact
# against approximate (final_position), on 1 and 2 workers.  Prints the
# wall time three ways:
#   job      one asynchronous job (POST, then poll /api/v1/jobs/{id} every
#            0.2 s; the time is the job's own elapsed_s);
#   split    as the page sends it: 10 synchronous sub-sweeps of 5 rows,
#            4 in flight (what goes through the load balancer);
#   fairness p50/max latency of a small compare (2 models, 201 samples)
#            sent one after another while a second job runs, against idle.
# No assertions: figures only.  Usage: bench/sweep.sh [BUILD_DIR]
set -euo pipefail
build=${1:-build-release}
tmp=$(mktemp -d)
pid=
trap '[ -n "$pid" ] && kill $pid 2>/dev/null; rm -rf "$tmp"' EXIT
base='{"models":["exact","approximate"],"torques":{"type":"constant","values":[0.05,0.25,-0.05,0.2]},"t_end":5,"samples":201}'
printf '{"base":%s,"parameters":[{"path":"/torques/values/0","from":-0.2,"to":0.2,"steps":50},{"path":"/torques/values/3","from":-0.2,"to":0.2,"steps":50}]}' "$base" > "$tmp/job"
printf '{"models":["exact","approximate"],"torques":{"type":"constant","values":[0.05,0.25,-0.05,0.2]},"t_end":5,"samples":201}' > "$tmp/single"
for c in $(seq 0 9); do
  /usr/bin/python3 - "$c" "$base" > "$tmp/part$c" <<'PY'
import json, sys
c, base = int(sys.argv[1]), json.loads(sys.argv[2])
xs = [-0.2 + 0.4 * k / 49 for k in range(49)] + [0.2]
print(json.dumps({"base": base, "parameters": [{"path": "/torques/values/0", "values": xs[5 * c:5 * c + 5]},
      {"path": "/torques/values/3", "from": -0.2, "to": 0.2, "steps": 50}]}))
PY
done
now() { date +%s.%N; }
post() { curl -s -o "$3" -w '%{http_code}' -H 'Content-Type: application/json' --data-binary @"$2" "http://127.0.0.1:$port$1"; }
latency() { # n -> prints sorted latencies (ms)
  for i in $(seq "$1"); do
    curl -s -o /dev/null -w '%{time_total}\n' -H 'Content-Type: application/json' --data-binary @"$tmp/single" \
      "http://127.0.0.1:$port/api/v1/compare"
  done | awk '{ printf "%.1f\n", $1 * 1000 }' | sort -n
}
echo "# $(nproc) cores; 2500 points x 2 models, t_end 5 s, 201 samples each"
printf '%-8s %-10s %10s %s\n' workers case seconds notes
for workers in 1 2; do
  rm -f "$tmp/port"
  "$build"/server/mecanum-server --port 0 --port-file "$tmp/port" --workers "$workers" --quiet &
  pid=$!
  for i in $(seq 100); do [ -s "$tmp/port" ] && break; sleep 0.05; done
  port=$(cat "$tmp/port")
  idle=$(latency 20)

  start_job() {
    code=$(curl -s -D "$tmp/h" -o "$tmp/r" -w '%{http_code}' -H 'Content-Type: application/json' -H 'Prefer: respond-async' \
      --data-binary @"$tmp/job" "http://127.0.0.1:$port/api/v1/sweep")
    [ "$code" = 202 ] || { echo "job refused: $code $(cat "$tmp/r")"; exit 1; }
    tr -d '\r' < "$tmp/h" | sed -n 's/^[Ll]ocation: //p'
  }
  loc=$(start_job)
  while :; do
    st=$(curl -s "http://127.0.0.1:$port$loc")
    case $st in *'"status":"done"'*) break ;; *'"status":"running"'*|*'"status":"queued"'*) sleep 0.2 ;; *) echo "job: $st"; exit 1 ;; esac
  done
  server_s=$(sed -n 's/.*"elapsed_s":\([0-9.e-]*\).*/\1/p' <<<"$st")
  printf '%-8s %-10s %10.2f %s\n' "$workers" job "$server_s" "$(awk -v s="$server_s" 'BEGIN { printf "%.2f ms per point", 1000 * s / 2500 }')"

  loc=$(start_job)
  busy=$(latency 20)
  curl -s -o /dev/null -X DELETE "http://127.0.0.1:$port$loc"

  t0=$(now)
  for c in $(seq 0 9); do echo "$c"; done | xargs -P 4 -I{} sh -c \
    "curl -s -o '$tmp/out{}' -w '%{http_code}\n' -H 'Content-Type: application/json' --data-binary @'$tmp/part{}' http://127.0.0.1:$port/api/v1/sweep" > "$tmp/codes"
  t1=$(now)
  printf '%-8s %-10s %10.2f %s\n' "$workers" split "$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')" "statuses: $(sort "$tmp/codes" | uniq -c | xargs)"
  printf '%-8s %-10s %10s %s\n' "$workers" fairness - "compare idle p50 $(sed -n 10p <<<"$idle") max $(tail -1 <<<"$idle") ms; during the job p50 $(sed -n 10p <<<"$busy") max $(tail -1 <<<"$busy") ms"
  kill "$pid"; wait "$pid" 2>/dev/null || true; pid=
done
