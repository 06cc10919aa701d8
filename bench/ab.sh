#!/usr/bin/env bash
# Two commits side by side in one run: each is built (Release, from a git
# worktree under build-ab/: worktree_build.sh), then serve.sh and sweep.sh run against A, B,
# A, B, so that drift of a shared machine falls on both.  Prints, per case,
# both runs of each and the ratio of the medians (B/A; req/s: above 1 is
# faster; seconds: below 1 is faster).  No assertions: figures only.
# Needs wrk (Debian); installs it if missing.
# Usage: bench/ab.sh [REV_A [REV_B [seconds-per-wrk-run]]]   (default HEAD~1 HEAD 3)
set -euo pipefail
cd "$(dirname "$0")/.."
a=$(git rev-parse --short "${1:-HEAD~1}")
b=$(git rev-parse --short "${2:-HEAD}")
secs=${3:-3}
dpkg-query -W -f='${Status}' wrk 2>/dev/null | grep -q 'install ok installed' ||
  { apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends wrk; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

da=$(bench/worktree_build.sh "$a")
db=$(bench/worktree_build.sh "$b")

echo "# $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); A = $a, B = $b; runs A B A B"
for round in 1 2; do
  for rev in a b; do
    dir=$([ $rev = a ] && echo "$da" || echo "$db")
    bash bench/serve.sh "$dir" "$secs" 2>/dev/null | awk 'NR > 2' > "$out/serve-$rev-$round"
    bash bench/sweep.sh "$dir" 2>/dev/null | awk '$2 == "job" || $2 == "split"' > "$out/sweep-$rev-$round"
  done
done

# serve.sh rows: workers, case (words), conns, req/s, p50, ... ; keyed by the text before conns
echo
echo "## serve.sh: req/s (and p50 ms), A runs | B runs | B/A of the medians"
printf '%-8s %-26s %-25s %-25s %s\n' workers case "A req/s (p50)" "B req/s (p50)" "B/A req/s"
paste -d'\n' "$out"/serve-a-1 "$out"/serve-a-2 "$out"/serve-b-1 "$out"/serve-b-2 | awk '
  { n = NF; key = $1; for (i = 2; i <= n - 7; i++) key = key " " $i
    rps = $(n - 5); p50 = $(n - 4); r = (NR - 1) % 4
    v[r] = rps; p[r] = p50
    if (r == 3) {
      split(key, kw, " "); w = kw[1]; c = substr(key, length(w) + 2)
      ma = (v[0] + v[1]) / 2; mb = (v[2] + v[3]) / 2
      printf "%-8s %-26s %-25s %-25s %.2f\n", w, c, v[0] "/" v[1] " (" p[0] "/" p[1] ")", v[2] "/" v[3] " (" p[2] "/" p[3] ")", (ma > 0 ? mb / ma : 0) } }'

echo
echo "## sweep.sh: a 50 x 50 map, seconds, A runs | B runs | B/A of the medians"
printf '%-8s %-10s %-15s %-15s %s\n' workers case A B "B/A"
paste -d'\n' "$out"/sweep-a-1 "$out"/sweep-a-2 "$out"/sweep-b-1 "$out"/sweep-b-2 | awk '
  { r = (NR - 1) % 4; v[r] = $3
    if (r == 3) printf "%-8s %-10s %-15s %-15s %.2f\n", $1, $2, v[0] "/" v[1], v[2] "/" v[3], (v[2] + v[3]) / (v[0] + v[1]) }'
