# The compose stack's load balancer, from the same base image (no other
# registry).  apt's cache (the downloaded .debs, pkgcache.bin and
# srcpkgcache.bin) is removed in the layer that filled it, or the image
# keeps it for good.
FROM debian:bookworm-slim
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends nginx-light \
 && apt-get clean \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/* /var/cache/debconf/*-old /usr/share/doc/* /usr/share/man/* \
      /etc/nginx/sites-enabled/* \
 && ln -sf /dev/stdout /var/log/nginx/access.log && ln -sf /dev/stderr /var/log/nginx/error.log
COPY docker/nginx.conf /etc/nginx/conf.d/mecanum.conf
COPY docker/nginx-start.sh /usr/local/bin/nginx-start
EXPOSE 8080
STOPSIGNAL SIGQUIT
# bash, not sh: /dev/tcp is a bash feature (dash would fail every check)
HEALTHCHECK --interval=10s --timeout=3s CMD ["/bin/bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080"]
# nginx, re-reading the replicas' addresses when one comes back on another
CMD ["/usr/local/bin/nginx-start"]
