#!/usr/bin/env bash
# End-to-end test of the container deployment: builds the images with docker
# or, where no Docker daemon answers, podman (prepared by
# ../shared/container/setup-podman.sh); starts docker/compose.yaml; checks
# /healthz, simulate and compare through nginx, spreading over replicas, a
# map split into parallel sub-sweeps reaching several replicas, an async
# sweep job in Redis polled through nginx, the edge's headers and JSON
# errors, the page under the edge's CSP in chromium, a replica that drops
# its connections (a lost sweep is not resent, a lost simulation is), a
# replica killed under load and started again, and a graceful stop; with
# podman, docker/k8s/ under kube play (docker/k8s/podman-play.sh); tears
# everything down.
# Prints figures; exits non-zero on the first failed check.
set -euo pipefail
cd "$(dirname "$0")/.."
project=mecanum-e2e
base=http://127.0.0.1:8080
pass=0
ok() { pass=$((pass + 1)); echo "ok - $*"; }
# on failure: what each container of the stack (the dropper and the kube play
# pods) last logged, for the CI log
die() {
  echo "FAIL: $*" >&2
  for c in $("$engine" ps -aq --filter "label=com.docker.compose.project=$project" 2>/dev/null) \
           $("$engine" ps -aq --filter "name=^(mecanum-(sim|redis)-pod-[0-9]+-|$project-dropper$)" 2>/dev/null); do
    echo "--- $("$engine" inspect -f '{{.Name}}' "$c"), last 30 lines:" >&2
    "$engine" logs -t "$c" 2>&1 | tail -30 >&2
  done
  exit 1
}

if command -v docker >/dev/null && docker info >/dev/null 2>&1; then
  engine=docker; compose=(docker compose); build_flags=()
else
  setup=../shared/container/setup-podman.sh
  [ -f "$setup" ] || die "no Docker daemon and no $setup"
  sh "$setup" >/dev/null
  export BUILDAH_ISOLATION=chroot
  engine=podman; compose=(podman-compose); build_flags=(--format docker) # keeps HEALTHCHECK
fi
echo "# engine: $engine"
compose+=(-p "$project" -f docker/compose.yaml)

# -v: a fresh Redis each run (the job counts below start from it)
down() { "${compose[@]}" down -v -t 5 >/dev/null 2>&1 || true; }
trap 'down; rm -f docker/extra-ca/*.crt' EXIT
down
# a TLS-intercepting proxy's CAs, if this host uses one (docker/extra-ca/README.md)
for crt in /usr/local/share/ca-certificates/*.crt; do
  [ -f "$crt" ] && cp "$crt" docker/extra-ca/
done

# :latest for compose.yaml, the release (CMakeLists.txt) for docker/k8s/
version=$(sed -n 's/^project(mecanum_sim VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)
# the stack's Redis password (a compose secret), made once per checkout
if [ ! -s docker/secrets/redis-password ]; then
  (umask 077; mkdir -p docker/secrets; head -c 24 /dev/urandom | base64 >docker/secrets/redis-password)
  chmod 0644 docker/secrets/redis-password # the containers' users read it; docker/secrets stays 0700
fi

t0=$(date +%s)
for image in mecanum-sim:Dockerfile mecanum-sim-lb:nginx.Dockerfile mecanum-sim-redis:redis.Dockerfile; do
  "$engine" build "${build_flags[@]}" -q -t "${image%%:*}:latest" -t "${image%%:*}:$version" -f "docker/${image#*:}" . >/dev/null
done
size() { "$engine" image inspect "$1:latest" --format '{{.Size}}' | awk '{printf "%.0f MB", $1/1e6}'; }
echo "# images built in $(( $(date +%s) - t0 )) s; runtime image: $(size mecanum-sim), load balancer $(size mecanum-sim-lb), Redis $(size mecanum-sim-redis)"
ok "images build"

"${compose[@]}" up -d >/dev/null 2>&1 || die "compose up"
for i in $(seq 1 60); do
  curl -sf -m 2 "$base/healthz" >/dev/null 2>&1 && break
  sleep 1
  [ "$i" = 60 ] && die "no /healthz through nginx after 60 s"
done
ok "/healthz through nginx"
# issue 23: the stack's Redis requires its password (redis-start, from the secret)
redis_c=$("$engine" ps -q --filter "label=com.docker.compose.project=$project" \
  --filter "label=com.docker.compose.service=redis" | head -n 1)
noauth=$("$engine" exec "$redis_c" redis-cli ping 2>&1 || true)
case "$noauth" in *NOAUTH*) ok "Redis refuses a client without the password" ;; *) die "Redis answered without a password: $noauth" ;; esac

json='Content-Type: application/json'
sim='{"model":"exact","torques":{"type":"constant","values":[0.05,0.25,-0.05,0.2]},"t_end":4,"samples":401}'
cmp='{"models":["exact","approximate","approximate_nonholonomic"],"torques":{"type":"constant","values":[0.05,0.25,-0.05,0.2]},"t_end":4,"samples":401}'
out=$(curl -sf -m 10 -H "$json" -d "$sim" "$base/api/v1/simulate") || die "simulate"
case "$out" in '{"model":"exact"'*'"series":{"t":[0,0.01,'*) ok "simulate through nginx" ;; *) die "simulate body: ${out:0:100}" ;; esac
out=$(curl -sf -m 10 -H "$json" -d "$cmp" "$base/api/v1/compare") || die "compare"
case "$out" in *'"divergence":{"approximate":{"position":['*) ok "compare through nginx" ;; *) die "compare body" ;; esac
# Bodies go into variables before they are matched: under pipefail,
# `curl | grep -q` fails whenever grep quits before curl's last write
# (curl then dies of SIGPIPE, exit 23), as a CI run once saw here.
page=$(curl -sf -m 5 "$base/") || die "page: no answer"
case "$page" in *'Mecanum robot explorer'*) ;; *) die "page body: ${page:0:100}" ;; esac
# every script and stylesheet the page names is in the image
for asset in $(grep -o '\(src\|href\)="[^"]*\.\(js\|css\|svg\)"' <<<"$page" | sed 's/.*="\(.*\)"/\1/'); do
  curl -sf -m 5 -o /dev/null "$base/${asset#/}" || die "the page's $asset is not served"
done
ok "the page and its assets through nginx"

declare -A seen=()
for i in $(seq 1 30); do
  who=$(curl -s -m 5 -D - -o /dev/null "$base/api/v1/models" | tr -d '\r' | sed -n 's/^X-Served-By: //Ip')
  [ -n "$who" ] && seen[$who]=1
done
[ "${#seen[@]}" -ge 2 ] || die "requests reached only ${!seen[*]}"
ok "30 requests spread over ${#seen[@]} replicas (${!seen[*]})"

# a map as the page sends it: 6 synchronous sub-sweeps at once, spread over
# the replicas by the balancer
tmp=$(mktemp -d)
for c in 0 1 2 3 4 5; do
  part="{\"base\":{\"torques\":{\"type\":\"constant\",\"values\":[0.1,0,0,0.1]},\"t_end\":3,\"samples\":31},\"parameters\":[{\"path\":\"/torques/values/1\",\"values\":[$(awk -v c=$c 'BEGIN { printf "%.2f,%.2f", -0.1 + 0.04 * c, -0.08 + 0.04 * c }')]},{\"path\":\"/torques/values/2\",\"from\":-0.1,\"to\":0.1,\"steps\":11}]}"
  curl -s -m 30 -D "$tmp/h$c" -o "$tmp/b$c" -H "$json" -d "$part" "$base/api/v1/sweep" &
done
wait
declare -A swept=()
for c in 0 1 2 3 4 5; do
  grep -q '^HTTP/1.1 200' "$tmp/h$c" || die "sub-sweep $c: $(head -1 "$tmp/h$c") $(head -c 200 "$tmp/b$c")"
  grep -q '"grid":{"approximate":\[\[' "$tmp/b$c" || die "sub-sweep $c body: $(head -c 200 "$tmp/b$c")"
  swept[$(tr -d '\r' < "$tmp/h$c" | sed -n 's/^X-Served-By: //Ip')]=1
done
[ "${#swept[@]}" -ge 2 ] || die "sub-sweeps reached only ${!swept[*]}"
ok "a 12 x 11 map in 6 parallel sub-sweeps through nginx, answered by ${#swept[@]} replicas"
rm -rf "$tmp"

# Redis jobs (issue 16): one async job through nginx, polled through nginx
# (any replica answers), its result fetched through nginx
job='{"base":{"torques":{"type":"constant","values":[0.1,0,0,0.1]},"t_end":3,"samples":31},"parameters":[{"path":"/torques/values/1","from":-0.1,"to":0.1,"steps":20},{"path":"/torques/values/2","from":-0.1,"to":0.1,"steps":20}]}'
# a replica answers 503 queue_unavailable until it has Redis's address and a
# connection (it retries once a second from its start; a container
# network's DNS can take tens of seconds at first): retry that, nothing else
for i in $(seq 1 60); do
  code=$(curl -s -m 10 -o "$tmp.post" -w '%{http_code}' -H "$json" -H 'Prefer: respond-async' -d "$job" "$base/api/v1/sweep") || code=000
  [ "$code" = 503 ] && grep -q queue_unavailable "$tmp.post" || break
  sleep 1
done
[ "$code" = 202 ] || die "async sweep: $code $(head -c 300 "$tmp.post" 2>/dev/null)"
out=$(cat "$tmp.post"); rm -f "$tmp.post"
id=$(printf '%s' "$out" | sed -n 's/.*"id":"\([0-9a-f]*\)".*/\1/p')
[ -n "$id" ] || die "no job id in: ${out:0:200}"
declare -A polled=()
status=
for i in $(seq 1 600); do
  h=$(curl -s -m 5 -D - -o "$tmp.job" "$base/api/v1/jobs/$id" | tr -d '\r')
  polled[$(printf '%s' "$h" | sed -n 's/^X-Served-By: //Ip')]=1
  status=$(sed -n 's/.*"status":"\([a-z]*\)".*/\1/p' "$tmp.job")
  [ "$status" = done ] && break
  [ "$status" = queued ] || [ "$status" = running ] || die "job $id: $(cat "$tmp.job")"
  sleep 0.2
done
[ "$status" = done ] || die "job $id not done after 120 s"
result=$(curl -sf -m 10 "$base/api/v1/jobs/$id/result") || die "job result: no answer"
case "$result" in *'"grid":{"approximate":[['*) ;; *) die "job result body: ${result:0:100}" ;; esac
rm -f "$tmp.job"
ok "a 400-point job through nginx: polled on ${#polled[@]} replicas (${!polled[*]}), result fetched"

# The edge's own answers (docker/nginx.conf): security headers, no version
# banner, nginx's 413 in the API's JSON error shape
h=$(curl -s -m 5 -D - -o /dev/null "$base/" | tr -d '\r')
for want in "Content-Security-Policy: default-src 'none'" 'X-Frame-Options: DENY' \
            'Referrer-Policy: no-referrer' 'X-Content-Type-Options: nosniff' 'Server: nginx'; do
  grep -qiF "$want" <<<"$h" || die "the page lacks '$want': $h"
done
[ "$(grep -ci '^X-Content-Type-Options:' <<<"$h")" = 1 ] || die "X-Content-Type-Options twice: $h"
grep -qi '^Server: nginx/' <<<"$h" && die "nginx names its version: $h"
code=$(head -c 1100000 /dev/zero | tr '\0' ' ' | curl -s -m 10 -o "$tmp.413" -w '%{http_code} %{content_type}' \
       -H "$json" --data-binary @- "$base/api/v1/simulate") || true
[ "$code" = '413 application/json' ] && grep -q '^{"error":{"code":"body_too_large","message":"[^"]*"}}$' "$tmp.413" \
  || die "an oversized body: $code $(head -c 200 "$tmp.413")"
rm -f "$tmp.413"
ok "the edge: security headers, no version banner, JSON 413"

# The page passes the edge's CSP in chromium (tests/browser/edge-csp.mjs)
if [ -x /usr/bin/chromium ] && [ -d tests/browser/node_modules/playwright-core ]; then
  node tests/browser/edge-csp.mjs "$base" "${ARTIFACT_DIR:-/tmp/mecanum-docker-artifacts}" || die "CSP violations on the page"
  ok "the page runs under the edge's CSP with no violation (1280 and 390 px)"
elif [ "${MECANUM_REQUIRE_BROWSER:-0}" = 1 ]; then
  die "no chromium or tests/browser/node_modules for the CSP check (MECANUM_REQUIRE_BROWSER=1)"
else
  echo "# SKIPPED: the CSP check needs /usr/bin/chromium and tests/browser/node_modules"
fi

# Exactly-once job submission (issue 26).  app3 is replaced by a replica
# that passes each request to app1, reads app1's whole answer (the job
# exists) and drops the connection (docker/test-dropper.pl).  nginx must
# answer such a lost sweep 502 and not resend it (a second job), but still
# resend a lost simulation.  Jobs are counted in Redis's mecanum:jobs, the
# list every replica shares (with the stack's password file where it has one).
jobs_in_redis() {
  local n
  n=$("$engine" exec "$redis" sh -c 'f=/run/secrets/redis-password
    [ -r "$f" ] && export REDISCLI_AUTH="$(head -n 1 "$f")"; redis-cli --raw ZCARD mecanum:jobs' 2>&1)
  case "$n" in '' | *[!0-9]*) die "ZCARD mecanum:jobs: $n" ;; esac
  echo "$n"
}
app3=$("$engine" ps -q --filter "label=com.docker.compose.project=$project" --filter label=com.docker.compose.service=app3)
redis=$("$engine" ps -q --filter "label=com.docker.compose.project=$project" --filter label=com.docker.compose.service=redis)
net=$("$engine" inspect -f '{{range $k, $v := .NetworkSettings.Networks}}{{$k}}{{end}}' "$app3")
"$engine" stop -t 5 "$app3" >/dev/null
dropper=$project-dropper
"$engine" rm -f "$dropper" >/dev/null 2>&1 || true
"$engine" run -d --name "$dropper" --network "$net" --network-alias app3 --entrypoint perl \
  -v "$PWD/docker/test-dropper.pl:/dropper.pl:ro" mecanum-sim:latest /dropper.pl app1:8080 >/dev/null
trap '"$engine" rm -f "$dropper" >/dev/null 2>&1; down; rm -f docker/extra-ca/*.crt' EXIT
# nginx-start reloads nginx once app3 resolves to the dropper (5 s polls)
for i in $(seq 1 120); do
  curl -s -m 5 -o /dev/null "$base/api/v1/models"
  "$engine" logs "$dropper" 2>/dev/null | grep -q '^relayed GET' && break
  [ "$i" = 120 ] && die "nginx never routed to the dropping replica"
  sleep 0.5
done
tiny='{"base":{"torques":{"type":"constant","values":[0.1,0,0,0.1]},"t_end":1,"samples":11},"parameters":[{"path":"/torques/values/1","values":[0,0.05]}]}'
lost_by_dropper() { "$engine" logs "$dropper" 2>/dev/null | grep -c "^dropped POST /api/v1/$1 (upstream $2)" || true; }
before=$(jobs_in_redis); sent=0; lost=0
# one POST at a time (each job done before the next: the per-client cap of
# 4 sweeps) until the dropper has lost one (then it is marked down for 5 s).
# At most 24 (the jobs kept, 64, must not fill up: ZCARD would stop growing)
for i in $(seq 1 24); do
  code=$(curl -s -m 10 -o "$tmp.post" -w '%{http_code}' -H "$json" -H 'Prefer: respond-async' -d "$tiny" "$base/api/v1/sweep") || code=000
  sent=$((sent + 1))
  case "$code" in
    202) id=$(sed -n 's/.*"id":"\([0-9a-f]*\)".*/\1/p' "$tmp.post")
         for j in $(seq 1 100); do
           curl -s -m 5 "$base/api/v1/jobs/$id" | grep -q '"status":"done"' && break
           [ "$j" = 100 ] && die "job $id not done in 10 s"
           sleep 0.1
         done ;;
    502) grep -q '^{"error":{"code":"bad_gateway","message":"[^"]*"}}$' "$tmp.post" || die "502 body: $(cat "$tmp.post")"
         lost=$((lost + 1)) ;;
    *) die "async sweep via the dropper: $code $(head -c 200 "$tmp.post")" ;;
  esac
  [ "$(lost_by_dropper sweep 202)" -ge 1 ] && break
  [ "$code" = 502 ] && sleep 0.5
done
rm -f "$tmp.post"
after=$(jobs_in_redis)
dropped=$(lost_by_dropper sweep 202)
echo "# exactly-once: $sent async sweeps sent, $dropped lost by the dropping replica, $lost answered 502; jobs in Redis $before -> $after"
[ "$dropped" = "$lost" ] || die "the replica lost $dropped sweeps' answers, nginx answered $lost of them 502: it resent the others"
[ "$lost" -ge 1 ] || die "no sweep reached the dropping replica in $sent"
[ $((after - before)) = "$sent" ] || die "$sent sweeps made $((after - before)) jobs"
ok "a sweep whose answer was lost is not resent: $sent POSTs made $sent jobs, $lost answered JSON 502"
sims=0
until [ "$(lost_by_dropper simulate 200)" -ge 1 ]; do
  sims=$((sims + 1)); [ "$sims" -le 40 ] || die "no simulation reached the dropping replica"
  out=$(curl -s -m 10 -w ' %{http_code}' -H "$json" -d "$sim" "$base/api/v1/simulate") || die "simulate via the dropper"
  [ "${out##* }" = 200 ] || die "simulate via the dropper: ${out: -200}"
  sleep 0.3
done
ok "a simulation whose answer was lost is resent: $sims answered 200"
"$engine" rm -f "$dropper" >/dev/null
"$engine" start "$app3" >/dev/null
for i in $(seq 1 120); do
  who=$(curl -s -m 5 -D - -o /dev/null "$base/api/v1/models" | tr -d '\r' | sed -n 's/^X-Served-By: //Ip')
  [ "$who" = app3 ] && break
  [ "$i" = 120 ] && die "app3 never served again after the dropper left"
  sleep 0.5
done

# kill a replica while 4 clients keep sending (until 4 s after the kill,
# twice nginx's connect timeout); count failures, and time the slowest
# request after the kill (what a client routed to the dead replica waits)
victim=$("$engine" ps -q --filter "label=com.docker.compose.project=$project" --filter label=com.docker.compose.service=app2)
[ -n "$victim" ] || die "no app2 container"
tmp=$(mktemp -d)
for c in 1 2 3 4; do
  ( while [ ! -f "$tmp/stop" ]; do
      when=before; [ -f "$tmp/killed" ] && when=after
      curl -s -m 15 -o /dev/null -w '%{http_code} %{time_total}\n' -H "$json" -d "$sim" "$base/api/v1/simulate" >> "$tmp/$when$c"
    done ) &
done
sleep 1.5
"$engine" kill "$victim" >/dev/null
touch "$tmp/killed"
sleep 4
touch "$tmp/stop"
wait
codes() { cat "$tmp"/before* "$tmp"/after* 2>/dev/null || true; } # no after* file: none sent after the kill
total=$(codes | wc -l); good=$(codes | grep -c '^200 ' || true)
after=$({ cat "$tmp"/after* 2>/dev/null || true; } | wc -l)
slowest=$({ cat "$tmp"/after* 2>/dev/null || true; } | awk '$2 > m { m = $2 } END { printf "%.2f", m }')
failed=$((total - good))
echo "# replica app2 killed under load: $good of $total requests succeeded ($after sent after the kill, the slowest of them took $slowest s), $failed failed"
[ "$after" -gt 0 ] || die "no request was sent after the kill: the load ended too early"
[ "$failed" -le 4 ] || die "$failed failures, more than the 4 that could have been in flight"
ok "a killed replica is routed around ($failed failed, at most 4 in flight)"

# the killed replica comes back (docker restarts it by its policy; podman
# without a service manager does not, so start it) and nginx uses it again
"$engine" start "$victim" >/dev/null
back=
for i in $(seq 1 120); do
  who=$(curl -s -m 5 -D - -o /dev/null "$base/api/v1/models" | tr -d '\r' | sed -n 's/^X-Served-By: //Ip')
  [ "$who" = app2 ] && { back=1; break; }
  sleep 0.5
done
[ -n "$back" ] || die "app2 was restarted but nginx never routed to it in 60 s"
ok "the restarted replica serves again"

# graceful stop: an in-flight slow simulation is answered, replicas exit 0.
# Every replica is up, so the request is on one of them when they stop.
slow='{"t_end":20,"samples":3,"torques":{"type":"sine","amplitude":[0.1,0.1,0.1,0.1],"frequency":[1000,1000,1000,1000]}}'
curl -s -m 30 -o /dev/null -w '%{http_code}\n' -H "$json" -d "$slow" "$base/api/v1/simulate" > "$tmp/slow" &
sleep 0.5
ids=$(for app in app1 app2 app3; do
        "$engine" ps -q --filter "label=com.docker.compose.project=$project" --filter label=com.docker.compose.service=$app
      done)
"$engine" stop -t 15 $ids >/dev/null
wait
[ "$(cat "$tmp/slow")" = 200 ] || die "in-flight request during stop got $(cat "$tmp/slow")"
for id in $ids; do
  code=$("$engine" inspect -f '{{.State.ExitCode}}' "$id")
  [ "$code" = 0 ] || die "replica exited $code after SIGTERM"
done
ok "stop is graceful: the in-flight request was answered and the replicas exited 0"
rm -rf "$tmp"

# docker/k8s/: checked offline (lock-down, release tags, the references of
# the kinds podman cannot play), then played under podman kube play
# (docker has none)
/usr/bin/python3 docker/k8s/check.py "$version" docker/k8s/*.yaml || die "docker/k8s/check.py"
ok "docker/k8s: every pod locked down, images tagged $version, selectors and ports refer to what exists"
if [ "$engine" = podman ]; then
  down
  . docker/k8s/podman-play.sh
else
  echo "# SKIPPED: docker/k8s/ is played by podman kube play only"
fi
echo "docker_test: $pass passed, 0 failed"
