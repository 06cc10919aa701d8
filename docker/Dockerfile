# mecanum-sim: the HTTP service and its page.
#   docker build -t mecanum-sim -f docker/Dockerfile .
#   docker run --rm -p 8080:8080 mecanum-sim
# Build stage: compilers, -dev packages, SUNDIALS built from Debian's source
# package (static, optimised: scripts/sundials.sh), npm for the page's
# assets; `cmake --install` stages the installed layout.  Runtime stage:
# libmicrohttpd, cJSON and hiredis (zlib is in the base), the binaries, the
# page and the presets; runs as an unprivileged user.
FROM debian:bookworm-slim AS build
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      gcc libc6-dev make cmake pkg-config dpkg-dev libcjson-dev libmicrohttpd-dev zlib1g-dev libhiredis-dev \
      nodejs npm ca-certificates \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
# optional CAs of a TLS-intercepting proxy (see docker/extra-ca/README.md)
COPY docker/extra-ca/ /usr/local/share/ca-certificates/extra/
RUN update-ca-certificates >/dev/null
# dependencies before sources, so code changes reuse these layers
ENV MECANUM_CACHE=/opt/mecanum-cache
COPY scripts/sundials.sh scripts/
RUN scripts/sundials.sh
COPY static/package.json static/package-lock.json static/
RUN cd static && NODE_EXTRA_CA_CERTS=/etc/ssl/certs/ca-certificates.crt \
      npm ci --no-audit --no-fund --omit=dev --loglevel=error
# everything .dockerignore lets in (presets/ too, when it exists)
COPY . .
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF -DMECANUM_BENCH=OFF \
      -DMECANUM_SUNDIALS_PREFIX="$(scripts/sundials.sh --cached)" -DCMAKE_INSTALL_PREFIX=/usr/local \
 && cmake --build /build -j"$(nproc)" \
 && DESTDIR=/stage cmake --install /build --strip >/dev/null

FROM debian:bookworm-slim AS runtime
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libmicrohttpd12 libcjson1 libhiredis0.14 \
 && apt-get clean \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/* /var/cache/debconf/*-old /usr/share/doc/* /usr/share/man/* \
 && groupadd --system --gid 10001 mecanum \
 && useradd --system --uid 10001 --gid 10001 --no-create-home --shell /usr/sbin/nologin mecanum
COPY --from=build /stage/usr/local/ /usr/local/
ENV MECANUM_PORT=8080 \
    MECANUM_BIND=0.0.0.0 \
    MECANUM_STATIC=/usr/local/share/mecanum/static \
    MECANUM_PRESETS=/usr/local/share/mecanum/presets
USER mecanum
EXPOSE 8080
STOPSIGNAL SIGTERM
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD ["/usr/local/bin/mecanum-server", "--probe"]
CMD ["/usr/local/bin/mecanum-server"]
