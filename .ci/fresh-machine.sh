#!/usr/bin/env bash
# CI stage: the README's two commands on a bare Debian 12, the proof behind
# "two commands on a fresh Debian 12 machine" (issue 18).
#
# A debian:bookworm-slim container (podman; base image from
# ../shared/container/setup-podman.sh) gets the repository as `git archive
# HEAD` with ../shared beside it, and nothing else installed: no node, no
# compiler.  Inside it, `./scripts/test.sh` runs as the README writes it
# (the browser, Redis, Python client and OpenAPI tests may not skip:
# MECANUM_REQUIRE_BROWSER=1, MECANUM_REQUIRE_REDIS=1,
# MECANUM_REQUIRE_NOTEBOOK=1, MECANUM_REQUIRE_CONTRACT=1), then
# `./scripts/run.sh` in the background, and the page `/`, GET
# /api/v1/presets and /metrics must answer 200, /metrics naming the
# optimised SUNDIALS that setup built.
#
# Kept between runs on one machine, to save downloads only: apt's downloaded
# .deb files and the SUNDIALS source package (never anything installed or
# built).  Under $MECANUM_CACHE (default ~/.cache/mecanum-sim)/fresh-machine.
# Behind a TLS-intercepting proxy, the host's extra CAs
# (/usr/local/share/ca-certificates/*.crt) reach npm as NODE_EXTRA_CA_CERTS;
# without such a proxy there are none and nothing is set.
# FRESH_REV=<rev> tests another commit (default HEAD).
set -euo pipefail
cd "$(dirname "$0")/.."
t0=$(date +%s)
image=docker.io/library/debian:bookworm-slim
cache=${MECANUM_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/mecanum-sim}/fresh-machine
die() { echo "fresh-machine: FAIL: $*" >&2; exit 1; }

[ -f ../shared/container/setup-podman.sh ] || die "no ../shared/container/setup-podman.sh"
sh ../shared/container/setup-podman.sh >/dev/null
export BUILDAH_ISOLATION=chroot

work=$(mktemp -d)
name=mecanum-fresh-$$
trap 'podman rm -f "$name" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
mkdir -p "$work/mecanum-sim" "$cache/apt-archives/partial" "$cache/sundials-src"
git archive "${FRESH_REV:-HEAD}" | tar -x -C "$work/mecanum-sim"
cp -a ../shared "$work/shared"
ca_env=()
cat /usr/local/share/ca-certificates/*.crt > "$work/extra-ca.pem" 2>/dev/null || true
[ -s "$work/extra-ca.pem" ] && ca_env=(-e NODE_EXTRA_CA_CERTS=/work/extra-ca.pem)

# What runs inside: a new user's session, then checks.
cat > "$work/session.sh" <<'EOF'
set -euo pipefail
cd /work/mecanum-sim
if command -v node >/dev/null; then echo "fresh-machine: the bare image has node $(node --version)" >&2; exit 1; fi
echo "# bare image: $(. /etc/os-release && echo "$PRETTY_NAME"), no node, no compiler"
./scripts/test.sh
echo "# node $(node --version) ($(command -v node), $(dpkg-query -W -f='${Version}' nodejs)); $(chromium --version)"
./scripts/run.sh > /tmp/run.log 2>&1 &
curl -s -o /dev/null --retry 300 --retry-delay 1 --retry-connrefused --max-time 2 http://localhost:8080/healthz \
  || { tail -n 30 /tmp/run.log; echo "fresh-machine: ./scripts/run.sh never answered" >&2; exit 1; }
for path in / /api/v1/presets /metrics; do
  code=$(curl -s -o /tmp/body -w '%{http_code}' "http://localhost:8080$path")
  [ "$code" = 200 ] || { echo "fresh-machine: GET $path answered $code" >&2; exit 1; }
  echo "ok - ./scripts/run.sh: GET $path 200 ($(wc -c < /tmp/body) bytes)"
done
grep '^mecanum_build_info' /tmp/body
grep -q '^mecanum_build_info{.*sundials_build="source-O3"' /tmp/body \
  || { echo "fresh-machine: the server is not linked with the optimised SUNDIALS" >&2; exit 1; }
EOF

echo "# fresh-machine: $(git rev-parse --short "${FRESH_REV:-HEAD}") in a bare $image"
podman run --name "$name" --rm \
  -v "$work:/work" -v "$cache/apt-archives:/var/cache/apt/archives" \
  -v "$cache/sundials-src:/root/.cache/mecanum-sim/src" \
  -e MECANUM_REQUIRE_BROWSER=1 -e MECANUM_REQUIRE_REDIS=1 -e MECANUM_REQUIRE_NOTEBOOK=1 \
  -e MECANUM_REQUIRE_CONTRACT=1 "${ca_env[@]}" \
  "$image" bash /work/session.sh \
  || die "the README's commands failed in a bare container (after $(( $(date +%s) - t0 )) s)"
echo "fresh-machine stage: passed in $(( $(date +%s) - t0 )) s"
