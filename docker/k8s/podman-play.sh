# Sourced by docker/test.sh (podman only, after the compose stack is down):
# runs docker/k8s/ under `podman kube play` and checks, on the running pods,
# the lock-down and that the page, a simulation and a Redis job work.
#
# What podman 4.3 lacks, and what this does instead:
# - Service, NetworkPolicy, PodDisruptionBudget, HorizontalPodAutoscaler and
#   Ingress are kinds it does not know: they are not played (only a real
#   cluster exercises them; docs/deployment.md).
# - No Service DNS: the pods join a podman network with DNS, where a pod's
#   name resolves; the Redis pod is reached as mecanum-redis-pod-0, the
#   name the Secret's url holds here (mecanum-redis, the Service, on a
#   cluster).  No Service in front of the replicas: the test sends to each
#   pod's address on that network (the host is on its bridge).
# - kube play publishes every containerPort on the host (the second replica
#   fails, "address already in use", and Redis would be on the host's
#   6379): the manifests are played without their `ports` lists, the named
#   probe ports spelled as numbers.  Nothing else is changed (checked).
# - Secrets come from podman's own store, in the form its kube play reads
#   ({"key": "base64"}), made from a fresh password.
# - Probes become podman health checks, which run only under systemd (none
#   here): the test asks /healthz and /readyz itself.
# - The PersistentVolumeClaim is a podman named volume, removed at the end.
k8s_t0=$(date +%s)
k8s_net=mecanum-k8s
k8s_tmp=$(mktemp -d)
# everything this made, whichever of it exists (under set -e: || true)
k8s_down() {
  for f in deployment redis; do
    [ ! -f "$k8s_tmp/$f.yaml" ] || podman kube down "$k8s_tmp/$f.yaml" >/dev/null 2>&1 || true
  done
  podman volume rm -f mecanum-redis-data >/dev/null 2>&1 || true
  podman secret rm mecanum-redis-auth >/dev/null 2>&1 || true
  podman network rm -f "$k8s_net" >/dev/null 2>&1 || true
  rm -rf "$k8s_tmp"
}
trap 'k8s_down; down; rm -f docker/extra-ca/*.crt' EXIT
k8s_down; k8s_tmp=$(mktemp -d)

# the overlay: no ports lists, numbered probe ports, and nothing else
for f in redis deployment; do
  sed -e '/^ *ports:$/{N;/containerPort/d}' -e 's/port: http}/port: 8080}/; s/port: redis}/port: 6379}/' \
    "docker/k8s/$f.yaml" > "$k8s_tmp/$f.yaml"
  changed=$(diff "docker/k8s/$f.yaml" "$k8s_tmp/$f.yaml" | grep '^[<>]' | grep -cv -e 'ports:$' -e 'containerPort' -e 'port: [a-z0-9]*}' || true)
  [ "$changed" = 0 ] || die "the podman overlay of $f.yaml changed more than ports"
done

pw=$(od -An -N24 -tx1 /dev/urandom | tr -d ' \n')
b64() { printf %s "$1" | base64 -w0; }
printf '{"password":"%s","url":"%s"}' "$(b64 "$pw")" "$(b64 "redis://:$pw@mecanum-redis-pod-0:6379/0")" > "$k8s_tmp/auth.json"
podman secret create mecanum-redis-auth "$k8s_tmp/auth.json" >/dev/null
rm -f "$k8s_tmp/auth.json"
podman network create "$k8s_net" >/dev/null
for f in redis deployment; do
  podman kube play --network "$k8s_net" "$k8s_tmp/$f.yaml" > "$k8s_tmp/$f.out" 2>&1 \
    || die "podman kube play $f.yaml: $(grep -v level= "$k8s_tmp/$f.out")"
done
pods="mecanum-redis-pod-0 mecanum-sim-pod-0 mecanum-sim-pod-1"
declare -A ip=()
for p in $pods; do
  infra=$(podman pod inspect "$p" --format '{{.InfraContainerID}}') || die "no pod $p"
  ip[$p]=$(podman inspect "$infra" --format "{{(index .NetworkSettings.Networks \"$k8s_net\").IPAddress}}")
  [ "$(podman pod inspect "$p" --format '{{len .InfraConfig.PortBindings}}')" = 0 ] || die "$p publishes a host port"
done
app0=http://${ip[mecanum-sim-pod-0]}:8080 app1=http://${ip[mecanum-sim-pod-1]}:8080
for a in "$app0" "$app1"; do
  for i in $(seq 1 60); do
    curl -sf -m 2 "$a/readyz" >/dev/null 2>&1 && break
    [ "$i" = 60 ] && die "kube: no /readyz from $a in 30 s"
    sleep 0.5
  done
  curl -sf -m 2 "$a/healthz" | grep -q '"status":"ok"' || die "kube: /healthz of $a"
done
ok "kube play: Redis and 2 replicas on a podman network, no host port, /readyz and /healthz answer"

# the lock-down as the kernel sees it: uid and gid, no capability at all,
# no new privileges, seccomp filtering, a read-only root
for c in mecanum-redis-pod-0-redis:10002 mecanum-sim-pod-0-mecanum-sim:10001 mecanum-sim-pod-1-mecanum-sim:10001; do
  id=${c#*:} c=${c%:*}
  st=$(podman exec "$c" cat /proc/1/status) || die "kube: no $c"
  for want in "Uid:	$id	$id	$id	$id" "Gid:	$id	$id	$id	$id" 'CapEff:	0000000000000000' \
              'CapBnd:	0000000000000000' 'NoNewPrivs:	1' 'Seccomp:	2'; do
    grep -qF "$want" <<<"$st" || die "kube: $c lacks '$want'"
  done
  podman exec "$c" sh -c ': > /probe' 2>/dev/null && die "kube: $c can write its root filesystem"
done
ok "kube: every container runs as its own uid and gid, without capabilities, under seccomp, read-only"

# Redis: a password, and protected mode
r=mecanum-redis-pod-0-redis
out=$(podman exec "$r" sh -c 'unset REDISCLI_AUTH; redis-cli -h "$(hostname -i)" ping' 2>&1) || true
case "$out" in NOAUTH*) ;; *) die "kube: Redis without the password answered: $out" ;; esac
podman exec "$r" redis-cli --raw config get protected-mode | grep -qx yes || die "kube: Redis without protected mode"
podman exec "$r" redis-cli --raw config get maxmemory | grep -qx 268435456 || die "kube: Redis without maxmemory 256mb"
ok "kube: Redis refuses a client without the password, protected mode on, maxmemory 256 MB"

page=$(curl -sf -m 5 "$app0/") || die "kube: page"
case "$page" in *'Mecanum robot explorer'*) ;; *) die "kube: page body ${page:0:100}" ;; esac
out=$(curl -sf -m 10 -H "$json" -d "$sim" "$app1/api/v1/simulate") || die "kube: simulate"
case "$out" in '{"model":"exact"'*'"series":{"t":[0,0.01,'*) ;; *) die "kube: simulate body ${out:0:100}" ;; esac
# a job in Redis: sent to one pod, polled on and fetched from the other
job='{"base":{"torques":{"type":"constant","values":[0.1,0,0,0.1]},"t_end":3,"samples":31},"parameters":[{"path":"/torques/values/1","from":-0.1,"to":0.1,"steps":10},{"path":"/torques/values/2","from":-0.1,"to":0.1,"steps":10}]}'
for i in $(seq 1 60); do
  code=$(curl -s -m 10 -o "$k8s_tmp/post" -w '%{http_code}' -H "$json" -H 'Prefer: respond-async' -d "$job" "$app0/api/v1/sweep") || code=000
  [ "$code" = 503 ] && grep -q queue_unavailable "$k8s_tmp/post" || break
  sleep 0.5
done
[ "$code" = 202 ] || die "kube: async sweep $code $(head -c 200 "$k8s_tmp/post")"
id=$(sed -n 's/.*"id":"\([0-9a-f]*\)".*/\1/p' "$k8s_tmp/post")
for i in $(seq 1 600); do
  h=$(curl -s -m 5 -D - -o "$k8s_tmp/job" "$app1/api/v1/jobs/$id" | tr -d '\r')
  grep -q '"status":"done"' "$k8s_tmp/job" && break
  grep -q '"status":"\(queued\|running\)"' "$k8s_tmp/job" || die "kube: job $id $(head -c 200 "$k8s_tmp/job")"
  [ "$i" = 600 ] && die "kube: job $id not done in 120 s"
  sleep 0.2
done
grep -qi '^X-Served-By: mecanum-sim-pod-1' <<<"$h" || die "kube: the poll was not answered by pod 1: $h"
result=$(curl -sf -m 10 "$app1/api/v1/jobs/$id/result") || die "kube: job result"
case "$result" in *'"grid":{"approximate":[['*) ;; *) die "kube: job result ${result:0:100}" ;; esac
ok "kube: the page, a simulation, and a 100-point Redis job sent to pod 0 and fetched from pod 1"
k8s_down
echo "# kube play checks took $(( $(date +%s) - k8s_t0 )) s"
