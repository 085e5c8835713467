# Images of the Lunar Lander service, built from the repository root:
#
#   scripts/docker-base-image.sh                      # debian:bookworm-slim, also without a registry
#   docker build -f docker/Dockerfile --target server  -t lander-server  .
#   docker build -f docker/Dockerfile --target trainer -t lander-trainer .
#
# The compose stack adds docker/pki/Dockerfile (its credentials), docker/prometheus/Dockerfile and
# docker/pushgateway/Dockerfile.
# Both final images are the same `runtime` stage (every binary, runtime libraries only, user
# `lander`) with their own entrypoint and health check; the trainer adds gnuplot for its plots.
# Shared layers are stored once.
# Plain Dockerfile syntax, no BuildKit-only features: the classic builder of docker-compose v1
# and of docker.io 20.10 builds it.

ARG BASE_IMAGE=debian:bookworm-slim

# ---- build: the Debian -dev packages and a Release build --------------------------------------
FROM ${BASE_IMAGE} AS build
ENV DEBIAN_FRONTEND=noninteractive
# The package list lives in one place, scripts/install-deps.sh (BUILD_PKGS); this layer is rebuilt
# only when that script changes.
COPY scripts/install-deps.sh /tmp/install-deps.sh
RUN bash /tmp/install-deps.sh --build-only && rm -rf /var/lib/apt/lists/*

WORKDIR /src
# Sources in the order they change least often; docs/ and tests/ are not sent (.dockerignore)
# and no test is built, so editing them never invalidates this stage.
COPY CMakeLists.txt ./
COPY proto/ proto/
COPY server/ server/
COPY client/ client/
COPY trainer/ trainer/

# x86-64-v3 (AVX2+FMA), never "native": the image must run on any recent x86-64 machine.
ARG LANDER_ARCH=x86-64-v3
ARG BUILD_JOBS=2
# The binaries the runtime stage contains; only their targets are built (no tests, benchmarks).
ARG LANDER_BINARIES="lander-server lander-client lander-train lander-sim"
RUN cmake -S /src -B /build -G Ninja \
      -DCMAKE_BUILD_TYPE=Release \
      -DLANDER_ARCH=${LANDER_ARCH} \
      -DLANDER_BUILD_TESTS=OFF \
      -DLANDER_BUILD_BENCHMARKS=OFF \
 && cmake --build /build -j${BUILD_JOBS} --target ${LANDER_BINARIES} \
 && mkdir -p /out/bin \
 && for b in ${LANDER_BINARIES}; do \
      f=$(find /build -type f -name "$b" -perm -u+x | head -n1); \
      if [ -z "$f" ]; then echo "docker build: binary $b was not built" >&2; exit 1; fi; \
      strip -o "/out/bin/$b" "$f"; \
    done \
 && echo "runtime packages the binaries link against (keep the runtime stage in sync):" \
 && ldd /out/bin/* | awk '$2 == "=>" && $3 ~ /^\// {print $3}' | sort -u \
      | while read -r lib; do dpkg -S "*/$(basename "$lib")" 2>/dev/null | head -n1 | cut -d: -f1; done \
      | sort -u | tr '\n' ' ' && echo
# Lets tooling find (and prune) superseded build-stage images: `docker image prune --filter
# label=org.lander.image` removes only untagged ones.
LABEL org.lander.image=build

# ---- runtime: libraries only, non-root ----------------------------------------------------------
FROM ${BASE_IMAGE} AS runtime
ENV DEBIAN_FRONTEND=noninteractive
# Runtime libraries of the binaries (the build stage prints the list it derives from ldd; the
# ldd check below fails the build if one is missing). tini reaps and forwards signals as PID 1.
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libprometheus-cpp-pull1.0 libprometheus-cpp-push1.0 \
      libprometheus-cpp-core1.0 \
      libbox2d2 libspdlog1.10 libfmt9 libcairo2 libgif7 tini \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/log/apt /var/log/dpkg.log
RUN groupadd --system --gid 10001 lander \
 && useradd --system --uid 10001 --gid 10001 --create-home --home-dir /home/lander \
      --shell /usr/sbin/nologin lander \
 && install -d -o lander -g lander /home/lander/runs
COPY --from=build /out/bin/ /usr/local/bin/
RUN if ldd /usr/local/bin/* | grep 'not found'; then \
      echo "docker build: a runtime library is missing from the runtime stage" >&2; exit 1; fi
USER lander
WORKDIR /home/lander
LABEL org.lander.image=runtime \
      org.opencontainers.image.title="Lunar Lander service" \
      org.opencontainers.image.description="LunarLander-v3 over gRPC: lander-server, lander-client, lander-train, lander-sim"

# ---- server: gRPC on 50051 (TLS + tokens), Prometheus metrics on 9464 -------------------------
# The default command serves TLS with bearer tokens from the credentials docker/pki/stack-pki.sh
# makes, mounted at /etc/lander/pki (compose.yaml mounts its `pki` volume there): without them it
# stops with an error naming the missing file. A plaintext server must say so itself:
#   docker run lander-server --listen=0.0.0.0:50051 --metrics=0.0.0.0:9464 --insecure
# The health check (no token needed) verifies the server with /etc/lander/pki/ca.pem when that
# file is there, and dials plaintext otherwise.
FROM runtime AS server
EXPOSE 50051 9464
HEALTHCHECK --interval=5s --timeout=3s --start-period=5s --retries=3 \
  CMD ["sh", "-c", "ca=/etc/lander/pki/ca.pem; if [ -r $ca ]; then exec lander-client --server 127.0.0.1:50051 --tls-ca $ca health; else exec lander-client --server 127.0.0.1:50051 health; fi"]
ENTRYPOINT ["tini", "--", "lander-server"]
CMD ["--listen", "0.0.0.0:50051", "--metrics", "0.0.0.0:9464", \
     "--tls-cert", "/etc/lander/pki/server.pem", "--tls-key", "/etc/lander/pki/server.key", \
     "--auth-tokens", "/etc/lander/pki/auth-tokens"]

# ---- trainer: PPO against a server, Prometheus metrics on 9465 ----------------------------------
# The only extra: gnuplot, which lander-train runs to draw training.png beside its CSV files.
FROM runtime AS trainer
USER root
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends gnuplot-nox \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/log/apt /var/log/dpkg.log
USER lander
EXPOSE 9465
ENTRYPOINT ["tini", "--", "lander-train"]
CMD ["--help"]
