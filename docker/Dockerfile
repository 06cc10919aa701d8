# mecanum-sim: the HTTP service and its page.
#   docker build -t mecanum-sim -f docker/Dockerfile .
#   docker run --rm -p 8080:8080 mecanum-sim
# Build stage: compilers, -dev packages (libsundials-dev pulls MPI/PETSc:
# they stay here), npm for the page's assets.  Runtime stage: three shared
# libraries, the binary and the static files; runs as an unprivileged user.
FROM debian:bookworm-slim AS build
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      gcc libc6-dev make cmake pkg-config libsundials-dev libcjson-dev libmicrohttpd-dev \
      nodejs npm ca-certificates \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
# optional CAs of a TLS-intercepting proxy (see docker/extra-ca/README.md)
COPY docker/extra-ca/ /usr/local/share/ca-certificates/extra/
RUN update-ca-certificates >/dev/null
# dependencies before sources, so code changes reuse these layers
COPY static/package.json static/package-lock.json static/
RUN cd static && NODE_EXTRA_CA_CERTS=/etc/ssl/certs/ca-certificates.crt \
      npm ci --no-audit --no-fund --omit=dev --loglevel=error
COPY CMakeLists.txt ./
COPY model model
COPY api api
COPY cli cli
COPY server server
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF -DMECANUM_BENCH=OFF \
 && cmake --build /build -j"$(nproc)" \
 && strip /build/server/mecanum-server /build/cli/mecanum-sim
COPY static static

FROM debian:bookworm-slim AS runtime
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libsundials-cvode6 libsundials-arkode5 libmicrohttpd12 libcjson1 \
 && apt-get clean \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/* /var/cache/debconf/*-old /usr/share/doc/* /usr/share/man/* \
 && useradd --system --uid 10001 --no-create-home --shell /usr/sbin/nologin mecanum
COPY --from=build /build/server/mecanum-server /build/cli/mecanum-sim /usr/local/bin/
COPY --from=build /src/static/index.html /src/static/app.js /src/static/map.js /src/static/style.css /src/static/favicon.svg /usr/share/mecanum/static/
COPY --from=build /src/static/node_modules/plotly.js-dist-min/plotly.min.js /usr/share/mecanum/static/node_modules/plotly.js-dist-min/
ENV MECANUM_PORT=8080 \
    MECANUM_BIND=0.0.0.0 \
    MECANUM_STATIC=/usr/share/mecanum/static
USER mecanum
EXPOSE 8080
STOPSIGNAL SIGTERM
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD ["/usr/local/bin/mecanum-server", "--probe"]
CMD ["/usr/local/bin/mecanum-server"]
