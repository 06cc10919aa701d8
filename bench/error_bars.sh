#!/usr/bin/env bash
# Error bars' cost (issue 24): the same divergence maps on several builds,
# one synchronous POST /api/v1/sweep each, alternating builds, 2 workers.
# Prints the server's CPU seconds (user + system, from /proc: less
# sensitive to other load than wall time) and the wall time (a job's own
# elapsed_s for the 50 x 50 map, which runs as a job).  Maps: the
# bench map of section 5 (50 x 50, final_position), motor-arc over v x
# omega (8 x 8, max_heading) and Figure 4 over M2 x M3 (6 x 6,
# final_position).  No assertions.  Usage: bench/error_bars.sh BUILD_DIR...
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: $0 BUILD_DIR..." >&2; exit 2; }
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
pid=
trap '[ -n "$pid" ] && kill "$pid" 2>/dev/null; rm -rf "$tmp"' EXIT
python3 - "$tmp" <<'PY'
import json, sys
d = sys.argv[1]
base = {"models": ["exact", "approximate"], "torques": {"type": "constant", "values": [0.05, 0.25, -0.05, 0.2]},
        "t_end": 5, "samples": 201}
json.dump({"base": base, "parameters": [{"path": "/torques/values/0", "from": -0.2, "to": 0.2, "steps": 50},
           {"path": "/torques/values/3", "from": -0.2, "to": 0.2, "steps": 50}]}, open(d + "/bench", "w"))
arc = json.load(open("presets/72-motor-arc.json"))["request"]
arc["samples"] = 201
v = {"from": 0.2, "to": 3, "steps": 8}
json.dump({"base": arc, "parameters": [dict(path="/drive/command/twist/values/0", **v),
           dict(path="/drive/command/twist/values/2", **v)], "metric": "max_heading"}, open(d + "/arc", "w"))
fig4 = json.load(open("presets/10-figure4.json"))["request"]
fig4["samples"] = 201
m = {"from": -0.1, "to": 0.1, "steps": 6}
json.dump({"base": fig4, "parameters": [dict(path="/torques/values/1", **m), dict(path="/torques/values/2", **m)]},
          open(d + "/fig4", "w"))
PY
cpu() { awk '{ print $14 + $15 }' "/proc/$1/stat"; }
tick=$(getconf CLK_TCK)
echo "# $(nproc) cores, load: $(uptime | sed 's/.*load/load/')"
printf '%-10s %-44s %8s %8s\n' map build cpu_s wall_s
for round in 1 2 3; do
  for map in bench arc fig4; do
    for build in "$@"; do
      rm -f "$tmp/port"
      "$build"/server/mecanum-server --port 0 --port-file "$tmp/port" --workers 2 --quiet &
      pid=$!
      for i in $(seq 100); do [ -s "$tmp/port" ] && break; sleep 0.05; done
      port=$(cat "$tmp/port")
      c0=$(cpu "$pid")
      wall=$(curl -s -o "$tmp/out" -w '%{time_total}' -H 'Content-Type: application/json' --data-binary @"$tmp/$map" \
        "http://127.0.0.1:$port/api/v1/sweep")
      # a map too large to answer at once becomes a job: wait for it (0.2 s polls)
      id=$(sed -n 's/^{"id":"\([0-9a-f]*\)".*/\1/p' "$tmp/out")
      while [ -n "$id" ]; do
        curl -s -o "$tmp/out" "http://127.0.0.1:$port/api/v1/jobs/$id"
        grep -q '"status":"done"' "$tmp/out" && { wall=$(sed -n 's/.*"elapsed_s":\([0-9.e-]*\).*/\1/p' "$tmp/out"); break; }
        grep -q '"status":"\(queued\|running\)"' "$tmp/out" || { echo "job: $(head -c 300 "$tmp/out")"; exit 1; }
        sleep 0.2
      done
      c1=$(cpu "$pid")
      grep -q '"grid"\|"status":"done"' "$tmp/out" || { echo "sweep failed: $(head -c 300 "$tmp/out")"; exit 1; }
      printf '%-10s %-44s %8.2f %8.2f\n' "$map" "$build" "$(awk -v a="$c0" -v b="$c1" -v t="$tick" 'BEGIN { print (b - a) / t }')" "$wall"
      kill "$pid"; wait "$pid" 2>/dev/null || true; pid=
    done
  done
done
echo "# load after: $(uptime | sed 's/.*load/load/')"
