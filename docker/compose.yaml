# The Lunar Lander stack: a server (one or more replicas), a PPO trainer that trains against it,
# and Prometheus scraping both. Written for Debian's docker-compose 1.29 (file format 2.4: it
# keeps `depends_on: condition: service_healthy`).
#
#   scripts/docker-base-image.sh                                 # once: debian:bookworm-slim
#   docker-compose -f docker/compose.yaml up --build             # train; Prometheus on :9090
#   LANDER_SERVER_PORTS=50051-50053 LANDER_SERVER_METRICS_PORTS=0 \
#     docker-compose -f docker/compose.yaml up --build --scale server=3   # three replicas
#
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
  server:
    build:
      <<: *build
      target: server
    image: ${LANDER_IMAGE_PREFIX:-lander}-server:${LANDER_TAG:-latest}
    init: false  # the image runs tini itself
    # --insecure: plaintext, no tokens on the compose network (the trainer reaches the servers
    # through it); the published ports stay on ${LANDER_BIND}. docs/security.md.
    command:
      - --listen=0.0.0.0:50051
      - --metrics=0.0.0.0:9464
      - --insecure
    ports:
      # A host port range lets `--scale server=N` publish one port of the range per replica.
      - "${LANDER_BIND:-127.0.0.1}:${LANDER_SERVER_PORTS:-50051}:50051"
      - "${LANDER_BIND:-127.0.0.1}:${LANDER_SERVER_METRICS_PORTS:-9464}:9464"
    healthcheck:
      test: ["CMD", "lander-client", "--server", "127.0.0.1:50051", "health"]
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
      - --metrics=0.0.0.0:9465
      - --output=/home/lander/runs/compose
    ports:
      - "${LANDER_BIND:-127.0.0.1}:${LANDER_TRAINER_METRICS_PORT:-9465}:9465"
    volumes:
      - runs:/home/lander/runs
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
  runs:
  prometheus:
