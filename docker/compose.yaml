# Three replicas of mecanum-server behind nginx; the page on http://localhost:8080
#   (umask 077; mkdir -p docker/secrets; head -c 24 /dev/urandom | base64 > docker/secrets/redis-password)
#   chmod 0644 docker/secrets/redis-password   # read by the containers' users; the directory stays 0700
#   docker compose -f docker/compose.yaml up --build
# Each response's X-Served-By header names the replica (its host name).
x-app: &app
  image: mecanum-sim:latest
  build:
    context: ..
    dockerfile: docker/Dockerfile
  environment:
    MECANUM_WORKERS: "2"
    MECANUM_DEADLINE: "30"
    MECANUM_GRACE: "10"
    # Docker's default address pools: the replicas are published only to
    # this compose network, whose peers are nginx (and our own containers),
    # so its X-Forwarded-For names the client (server/http/client_addr.h).
    MECANUM_TRUSTED_PROXY: "172.16.0.0/12,192.168.0.0/16,10.0.0.0/8"
    # Sweep jobs live in Redis: any replica answers /api/v1/jobs/..., all
    # of them compute a job's points, and a job survives a replica's death.
    # Redis requires a password, read from the secret (never in the URL,
    # which `docker inspect` shows).
    MECANUM_REDIS: "redis://redis:6379/0"
    MECANUM_REDIS_PASSWORD_FILE: /run/secrets/redis-password
  secrets: [redis-password]
  depends_on: [redis]
  restart: unless-stopped
  stop_grace_period: 15s
  healthcheck:
    test: ["CMD", "/usr/local/bin/mecanum-server", "--probe"]
    interval: 10s
    timeout: 3s
    retries: 3

services:
  redis:
    image: mecanum-sim-redis:latest
    build:
      context: ..
      dockerfile: docker/redis.Dockerfile
    volumes:
      - redis-data:/data   # the append-only file: running jobs survive a restart
    environment:
      REDIS_MAXMEMORY: 256mb   # 64 jobs of 10000 points take about 100 MB at their peak
    secrets: [redis-password]  # requirepass, from /run/secrets/redis-password
    restart: unless-stopped
  app1:
    <<: *app
    hostname: app1
  app2:
    <<: *app
    hostname: app2
  app3:
    <<: *app
    hostname: app3
  lb:
    image: mecanum-sim-lb:latest
    build:
      context: ..
      dockerfile: docker/nginx.Dockerfile
    ports:
      - "8080:8080"
    depends_on: [app1, app2, app3]
    restart: unless-stopped
    stop_grace_period: 15s # nginx finishes in-flight requests (SIGQUIT)
volumes:
  redis-data:
secrets:
  redis-password:
    file: ./secrets/redis-password
