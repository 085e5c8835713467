# The Lunar Lander stack: a server (one or more replicas), a PPO trainer that trains against it,
# Prometheus scraping both, and a Pushgateway that keeps the trainer's final metrics after it
# exits. Written for Debian's docker-compose 1.29 (file format 2.4: it keeps `depends_on:
# condition: service_healthy`, and 1.29 adds `service_completed_successfully`).
#
#   scripts/docker-base-image.sh                                 # once: debian:bookworm-slim
#   docker-compose -f docker/compose.yaml up --build             # train; Prometheus on :9090
#   LANDER_SERVER_PORTS=50051-50053 LANDER_SERVER_METRICS_PORTS=0 \
#     docker-compose -f docker/compose.yaml up --build --scale server=3   # three replicas
#
# gRPC between the containers is TLS with bearer tokens: the `pki` service makes a throwaway CA,
# the server certificate (SAN `server`, `localhost`, 127.0.0.1) and the tokens into the `pki`
# volume before anything else starts (docker/pki/stack-pki.sh; nothing secret is in the
# repository, and `down -v` throws it away). The servers and the trainer mount it read-only at
# /etc/lander/pki. Metrics endpoints are plaintext HTTP, bound to all addresses explicitly.
# Every published port binds to ${LANDER_BIND} (127.0.0.1 unless set); a port variable of 0
# publishes on an ephemeral port (`docker-compose port SERVICE PORT` tells which).
# More in docs/docker.md.
version: "2.4"

x-build: &build
  context: ..
  dockerfile: docker/Dockerfile
  args:
    BASE_IMAGE: ${LANDER_BASE_IMAGE:-debian:bookworm-slim}
    BUILD_JOBS: ${LANDER_BUILD_JOBS:-2}

services:
  # Runs once per `up` and exits 0; keeps a still valid set (see docker/pki/Dockerfile).
  pki:
    build:
      context: ..
      dockerfile: docker/pki/Dockerfile
      args:
        BASE_IMAGE: ${LANDER_BASE_IMAGE:-debian:bookworm-slim}
    image: ${LANDER_IMAGE_PREFIX:-lander}-pki:${LANDER_TAG:-latest}
    volumes:
      - pki:/pki
    restart: "no"

  server:
    build:
      <<: *build
      target: server
    image: ${LANDER_IMAGE_PREFIX:-lander}-server:${LANDER_TAG:-latest}
    init: false  # the image runs tini itself
    depends_on:
      pki:
        condition: service_completed_successfully
    command:
      - --listen=0.0.0.0:50051
      - --metrics=0.0.0.0:9464
      - --tls-cert=/etc/lander/pki/server.pem
      - --tls-key=/etc/lander/pki/server.key
      - --auth-tokens=/etc/lander/pki/auth-tokens
    volumes:
      - pki:/etc/lander/pki:ro
    read_only: true
    ports:
      # A host port range lets `--scale server=N` publish one port of the range per replica.
      - "${LANDER_BIND:-127.0.0.1}:${LANDER_SERVER_PORTS:-50051}:50051"
      - "${LANDER_BIND:-127.0.0.1}:${LANDER_SERVER_METRICS_PORTS:-9464}:9464"
    healthcheck:
      # Health needs no token; TLS is verified like any client's (127.0.0.1 is a SAN).
      test: ["CMD", "lander-client", "--server", "127.0.0.1:50051",
             "--tls-ca", "/etc/lander/pki/ca.pem", "health"]
      interval: 5s
      timeout: 3s
      retries: 3
      start_period: 5s
    restart: "no"

  trainer:
    build:
      <<: *build
      target: trainer
    image: ${LANDER_IMAGE_PREFIX:-lander}-trainer:${LANDER_TAG:-latest}
    depends_on:
      server:
        condition: service_healthy
      pushgateway:
        condition: service_healthy
    # dns:/// resolves `server` to every replica and --round-robin spreads the trainer's session
    # streams over them (each stream is pinned to one replica for its life), so --streams
    # spreads the envs across the replicas. When a replica goes away the trainer re-makes its
    # envs on the others (for up to --retry-timeout seconds).
    command:
      - train
      - --server=dns:///server:50051
      - --round-robin
      - --streams=${LANDER_TRAIN_STREAMS:-4}
      - --envs=${LANDER_TRAIN_ENVS:-16}
      - --steps=${LANDER_TRAIN_STEPS:-1000000}
      - --stop-when-solved=${LANDER_TRAIN_STOP_WHEN_SOLVED:-false}
      # Past the solve every validation keeps the best policy in best.bin; over a whole 1M-step
      # budget every 25 updates keeps validation (32 envs to the end of an episode) from costing
      # more than the training itself.
      - --validate-every=${LANDER_TRAIN_VALIDATE_EVERY:-25}
      - --retry-timeout=${LANDER_TRAIN_RETRY_TIMEOUT:-300}
      - --tls-ca=/etc/lander/pki/ca.pem
      - --token-file=/etc/lander/pki/trainer.token
      - --metrics=0.0.0.0:9465
      # The final values (and one push every --push-every seconds) stay in the Pushgateway,
      # which Prometheus scrapes after the trainer has exited.
      - --pushgateway=http://pushgateway:9091
      - --output=/home/lander/runs/compose
    ports:
      - "${LANDER_BIND:-127.0.0.1}:${LANDER_TRAINER_METRICS_PORT:-9465}:9465"
    volumes:
      - runs:/home/lander/runs
      - pki:/etc/lander/pki:ro
    restart: "no"

  pushgateway:
    build:
      context: pushgateway
      args:
        BASE_IMAGE: ${LANDER_BASE_IMAGE:-debian:bookworm-slim}
    image: ${LANDER_IMAGE_PREFIX:-lander}-pushgateway:${LANDER_TAG:-latest}
    ports:
      - "${LANDER_BIND:-127.0.0.1}:${LANDER_PUSHGATEWAY_PORT:-9091}:9091"
    restart: "no"

  prometheus:
    build:
      context: .
      dockerfile: prometheus/Dockerfile
      args:
        BASE_IMAGE: ${LANDER_BASE_IMAGE:-debian:bookworm-slim}
    image: ${LANDER_IMAGE_PREFIX:-lander}-prometheus:${LANDER_TAG:-latest}
    ports:
      - "${LANDER_BIND:-127.0.0.1}:${LANDER_PROMETHEUS_PORT:-9090}:9090"
    volumes:
      - prometheus:/prometheus
    restart: "no"

volumes:
  pki:
  runs:
  prometheus:
