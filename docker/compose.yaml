# Three replicas of mecanum-server behind nginx; the page on http://localhost:8080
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
  restart: unless-stopped
  stop_grace_period: 15s
  healthcheck:
    test: ["CMD", "/usr/local/bin/mecanum-server", "--probe"]
    interval: 10s
    timeout: 3s
    retries: 3

services:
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
