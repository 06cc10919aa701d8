# Redis for the compose stack's sweep jobs (issue 16): Debian's redis-server
# on the same base image as the app, append-only file on, data in /data
# (a volume), user redis with a fixed uid/gid 10002 (k8s fsGroup).  No host
# port: only the replicas on the compose network use it.  A password is
# required (issue 23): redis-start reads it from the secret file
# REDIS_PASSWORD_FILE (/run/secrets/redis-password), the same file the
# replicas get as MECANUM_REDIS_PASSWORD_FILE; maxmemory is set.
FROM debian:bookworm-slim
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends redis-server \
 && apt-get clean \
 && rm -rf /var/lib/apt/lists/* \
 && groupmod -g 10002 redis && usermod -u 10002 -g 10002 redis \
 && mkdir -p /data && chown redis:redis /data
COPY docker/redis-start.sh /usr/local/bin/redis-start
USER redis
WORKDIR /data
EXPOSE 6379
CMD ["/usr/local/bin/redis-start"]
# the password from the same file, in redis-cli's environment (not its arguments)
HEALTHCHECK --interval=10s --timeout=3s --retries=3 \
  CMD REDISCLI_AUTH="$(head -n 1 "${REDIS_PASSWORD_FILE:-/run/secrets/redis-password}")" redis-cli ping | grep -q PONG
