#!/usr/bin/env bash
# Containerised integration test of the deployment in docker/: builds the images from the working
# tree, brings up docker/compose.yaml with three server replicas, Prometheus, the Pushgateway and
# the trainer, and checks what a user of that stack relies on:
#   1. the `pki` service makes the stack's throwaway CA, certificates and tokens and exits 0
#      before the servers start; every replica turns healthy through the gRPC health service
#      over TLS (the HEALTHCHECK) and Prometheus finds all three by DNS service discovery;
#   2. lander-client, run from another container on the stack's network, plays 2 heuristic
#      episodes against the server over TLS with a token; without a token, or with a wrong one,
#      it is refused UNAUTHENTICATED; in plaintext or trusting another CA it fails the handshake;
#   3. the trainer's 4 session streams land on more than one replica (round-robin over
#      dns:///server:50051);
#   4. every replica is rolled mid-run, one by one, as docs/docker.md "Rolling the servers one
#      by one" says (docker stop: SIGTERM, drain; docker start; healthy before the next): the
#      trainer's envs move off each (resume: rebuilt from their journal, docs/reliability.md)
#      without an env failure, and it carries on;
#   5. the bounded run (2^19 env steps) ends by itself with exit 0 and leaves its
#      checkpoint, CSV files and plot in the runs volume;
#   6. Prometheus scraped the trainer's rewards, losses and counters and the replicas' step,
#      episode and session metrics from their targets;
#   7. the trainer's final mean return, pushed to the Pushgateway, is still in Prometheus (an
#      instant query) after the trainer has exited, and equals the mean of the last 100 returns
#      in its episodes.csv;
#   8. the roll lost no step: the same training run made again on the undisturbed stack gives
#      byte-identical episodes.csv, updates.csv and validations.csv, and checkpoint.bin and
#      best.bin hold the same networks and optimiser state (`lander-train compare`).
# Everything is torn down on exit, failure and interruption included; on failure the stack's logs
# are printed and kept in WORK_DIR.
#
# Usage: compose_stack_test.sh SOURCE_DIR WORK_DIR
# Exit: 0 pass, 1 fail, 77 skip (no Docker engine can be had; set LANDER_DOCKER_TESTS_REQUIRED=1
# to make that a failure instead).
# Environment: LANDER_DOCKER_BUILD_JOBS (default 2).
set -euo pipefail

readonly SKIP_CODE=77
src="$(cd "${1:?usage: $0 SOURCE_DIR WORK_DIR}" && pwd)"
work="${2:?usage: $0 SOURCE_DIR WORK_DIR}"
mkdir -p "$work"
work="$(cd "$work" && pwd)"
readonly project="landerctest$$"
readonly tag="ctest"
readonly t0=$SECONDS

log() { printf '[docker-test %4ds] %s\n' "$((SECONDS - t0))" "$*"; }
die() { log "FAIL: $*"; exit 1; }
skip() {
  if [[ "${LANDER_DOCKER_TESTS_REQUIRED:-0}" == 1 ]]; then die "no Docker engine: $*"; fi
  printf '\n%s\n%s\n%s\n\n' "************************************************************" \
    "SKIP: containerised tests not run: $*" \
    "************************************************************"
  skipped=1
  exit "$SKIP_CODE"
}

# ---- a Docker engine -----------------------------------------------------------------------
started_dockerd_pid=""
stop_dockerd() {
  [[ -n "$started_dockerd_pid" ]] || return 0
  log "stopping the dockerd this test started (pid $started_dockerd_pid)"
  kill "$started_dockerd_pid" 2>/dev/null || true
  for _ in $(seq 30); do kill -0 "$started_dockerd_pid" 2>/dev/null || break; sleep 1; done
  started_dockerd_pid=""
}

ensure_engine() {
  command -v docker >/dev/null || skip "the docker client is not installed"
  command -v docker-compose >/dev/null || skip "docker-compose is not installed"
  if docker info >/dev/null 2>&1; then return 0; fi
  [[ $(id -u) -eq 0 ]] || skip "no Docker engine running and not root, so cannot start dockerd"
  command -v dockerd >/dev/null || skip "no Docker engine running and dockerd is not installed"
  log "starting dockerd (log: $work/dockerd.log)"
  dockerd >"$work/dockerd.log" 2>&1 &
  started_dockerd_pid=$!
  for _ in $(seq 60); do
    if docker info >/dev/null 2>&1; then return 0; fi
    kill -0 "$started_dockerd_pid" 2>/dev/null || break
    sleep 1
  done
  tail -n 20 "$work/dockerd.log" || true
  local why="did not answer within 60 s"
  kill -0 "$started_dockerd_pid" 2>/dev/null || why="exited"
  stop_dockerd
  skip "dockerd $why (log: $work/dockerd.log)"
}

# ---- the stack -----------------------------------------------------------------------------
# Published ports are ephemeral (0) so that the test never collides with a stack a user runs.
export LANDER_IMAGE_PREFIX=lander LANDER_TAG="$tag" LANDER_BIND=127.0.0.1
export LANDER_SERVER_PORTS=0 LANDER_SERVER_METRICS_PORTS=0 LANDER_TRAINER_METRICS_PORT=0
export LANDER_PROMETHEUS_PORT=0 LANDER_PUSHGATEWAY_PORT=0
compose_cmd=(docker-compose --ansi never -f "$src/docker/compose.yaml" -p "$project")
compose() { "${compose_cmd[@]}" "$@"; }

failed=1
skipped=0
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  set +e
  if ((failed)) && [[ -n "${stack_up:-}" ]]; then
    compose ps >"$work/compose-ps.txt" 2>&1
    compose logs --no-color --timestamps >"$work/compose-logs.txt" 2>&1
    log "stack state:"; cat "$work/compose-ps.txt"
    log "last 150 lines of the stack's logs (all of them: $work/compose-logs.txt):"
    tail -n 150 "$work/compose-logs.txt"
  fi
  if [[ -n "${stack_up:-}" ]]; then
    log "tearing down $project"
    timeout 120 "${compose_cmd[@]}" down --volumes --remove-orphans --timeout 5 >"$work/compose-down.txt" 2>&1 ||
      log "docker-compose down failed (see $work/compose-down.txt)"
  fi
  stop_dockerd
  local outcome=passed
  if ((skipped)); then outcome=SKIPPED; elif ((failed)); then outcome=FAILED; fi
  log "done in $((SECONDS - t0)) s: $outcome"
  exit "$rc"
}
trap cleanup EXIT
trap 'log "interrupted"; exit 1' INT TERM

# The whole run ends within this many seconds (below the ctest TIMEOUT of 2400, which kills
# without a chance to clean up): every timeout below is clipped to what is left of it.
readonly budget_end=$((t0 + ${LANDER_DOCKER_TEST_BUDGET:-2100}))
clip() {  # clip SECONDS: SECONDS, or what is left of the budget if less (at least 1)
  local left=$((budget_end - SECONDS))
  ((left < 1)) && left=1
  echo $(($1 < left ? $1 : left))
}

# wait_until SECONDS WHAT COMMAND...: polls COMMAND every 2 s.
wait_until() {
  local limit; limit=$(clip "$1"); local what=$2; shift 2
  local deadline=$((SECONDS + limit))
  until "$@"; do
    ((SECONDS < deadline)) || die "timed out after ${limit}s waiting for $what"
    sleep 2
  done
}

# prom_value QUERY: the value of an instant query that yields one sample, or "" when none.
prom_value() {
  curl -sS --max-time 5 --data-urlencode "query=$1" "$prom_url/api/v1/query" |
    python3 -c 'import json,sys
r = json.load(sys.stdin)
if r.get("status") != "success": sys.exit("prometheus: " + r.get("error", "?"))
res = r["data"]["result"]
print(res[0]["value"][1] if res else "")'
}
# prom_at_least QUERY MIN: the query has a sample >= MIN.
prom_at_least() {
  local v; v="$(prom_value "$1")" || return 1
  [[ -n "$v" ]] && python3 -c "import sys; sys.exit(0 if float('$v') >= float('$2') else 1)"
}

containers_of() { compose ps -q "$1"; }
healthy_count() {
  local n=0 c
  for c in $(containers_of server); do
    [[ "$(docker inspect -f '{{.State.Health.Status}}' "$c" 2>/dev/null)" == healthy ]] && n=$((n + 1))
  done
  echo "$n"
}
all_servers_healthy() { [[ "$(healthy_count)" -eq "$1" ]]; }
container_exited() { [[ "$(docker inspect -f '{{.State.Status}}' "$1")" == exited ]]; }

# Stacks of earlier runs that were killed before they could clean up (project landerctest<pid>
# whose pid is gone) are removed, so that reruns on one machine do not pile up containers.
reap_stale_runs() {
  local p pid
  for p in $(docker ps -a --filter label=com.docker.compose.project \
    --format '{{.Label "com.docker.compose.project"}}' | sort -u); do
    [[ "$p" =~ ^landerctest([0-9]+)$ ]] || continue
    pid=${BASH_REMATCH[1]}
    kill -0 "$pid" 2>/dev/null && continue
    log "removing the stack of an earlier, killed run: $p"
    timeout 120 docker-compose --ansi never -f "$src/docker/compose.yaml" -p "$p" \
      down --volumes --remove-orphans --timeout 1 >/dev/null 2>&1 || true
  done
}

ensure_engine
# One run at a time on an engine: the runs share the image tags.
exec 9>/tmp/lander-docker-test.lock
flock -w "$(clip 1800)" 9 || die "another containerised test run held the lock too long"
reap_stale_runs

log "base image"
timeout "$(clip 600)" "$src/scripts/docker-base-image.sh" || die "could not provide debian:bookworm-slim"

# ---- images from the working tree ----------------------------------------------------------
build() {  # build NAME ARGS...: logs to $work/build-NAME.log, prints its tail on failure
  local name=$1; shift
  local start=$SECONDS
  if ! timeout "$(clip 1500)" docker build "$@" >"$work/build-$name.log" 2>&1; then
    tail -n 60 "$work/build-$name.log"
    die "docker build of $name failed (full log: $work/build-$name.log)"
  fi
  log "built $name in $((SECONDS - start)) s"
}
# Both images come from one snapshot of the tree, so that edits made while the first one builds
# cannot make the second rebuild the C++ stage (or mix two versions of the sources).
ctx="$work/context"
rm -rf "$ctx" && mkdir -p "$ctx"
tar -C "$src" --exclude=.git --exclude='./build*' --exclude=./docs --exclude=./tests \
  --exclude=./reference --exclude=./out --exclude=./runs --exclude=__pycache__ -c . |
  tar -C "$ctx" -x
jobs_arg=(--build-arg "BUILD_JOBS=${LANDER_DOCKER_BUILD_JOBS:-2}")
# The build stage is tagged too, so that pruning untagged images below keeps its cache.
build build-stage -f "$ctx/docker/Dockerfile" --target build "${jobs_arg[@]}" -t "lander-build:$tag" "$ctx"
build server -f "$ctx/docker/Dockerfile" --target server "${jobs_arg[@]}" -t "lander-server:$tag" "$ctx"
build trainer -f "$ctx/docker/Dockerfile" --target trainer "${jobs_arg[@]}" -t "lander-trainer:$tag" "$ctx"
build prometheus -f "$ctx/docker/prometheus/Dockerfile" -t "lander-prometheus:$tag" "$ctx/docker"
build pushgateway -f "$ctx/docker/pushgateway/Dockerfile" -t "lander-pushgateway:$tag" "$ctx/docker/pushgateway"
build pki -f "$ctx/docker/pki/Dockerfile" -t "lander-pki:$tag" "$ctx"
rm -rf "$ctx"
# Images of earlier runs that these builds superseded (untagged now): gigabytes after a few runs.
docker image prune -f --filter label=org.lander.image >/dev/null || true
for i in server trainer prometheus pushgateway pki; do
  log "image lander-$i:$tag $(docker image inspect -f '{{.Size}}' "lander-$i:$tag" | awk '{printf "%.0f MB", $1 / 1e6}')"
done
compose config -q || die "docker/compose.yaml does not validate"

# ---- 1. the stack's credentials, three healthy replicas and Prometheus ---------------------
stack_up=1
log "starting pki, 3 server replicas, Prometheus and the Pushgateway ($project)"
# `up` starts `pki` first (a dependency of `server`) and the servers only once it exited 0.
timeout "$(clip 120)" "${compose_cmd[@]}" up -d --no-build --scale server=3 server prometheus \
  pushgateway || die "docker-compose up failed"
pki_c="$(compose ps -q pki)"
[[ -n "$pki_c" ]] && container_exited "$pki_c" &&
  [[ "$(docker inspect -f '{{.State.ExitCode}}' "$pki_c")" -eq 0 ]] ||
  die "the pki service did not run to exit 0 before the servers: $(docker logs "$pki_c" 2>&1 | tail -5)"
docker logs "$pki_c" 2>&1 | tail -n 1
wait_until 90 "3 healthy server replicas (HEALTHCHECK: lander-client health)" all_servers_healthy 3
prom_url="http://$(compose port prometheus 9090)"
wait_until 60 "Prometheus ready at $prom_url" curl -sf --max-time 3 "$prom_url/-/ready" -o /dev/null
wait_until 60 "Prometheus to find the 3 replicas by DNS and scrape them" \
  prom_at_least 'count(up{job="lander-server"} == 1)' 3
log "3 replicas healthy and scraped"
# The training page (docker/prometheus/consoles) is served by the image's Prometheus with the
# console library its Debian package ships; tests/monitoring checks that its graphs draw.
page="$(curl -sf --max-time 5 "$prom_url/consoles/lander.html")" ||
  die "Prometheus does not serve the training page /consoles/lander.html"
grep -q 'lander_trainer_episode_return_mean100' <<<"$page" || die "the training page lacks its graphs"
curl -sf --max-time 5 "$prom_url/classic/static/js/prom_console.js" -o /dev/null ||
  die "the image's Prometheus lacks its console library (prom_console.js)"

# ---- 2. a client in another container: TLS and a token, or refused ------------------------
log "lander-client play from a separate container on the stack's network (TLS, client.token)"
network="$(docker inspect -f '{{range $k, $v := .NetworkSettings.Networks}}{{$k}}{{end}}' \
  "$(containers_of server | head -n1)")"
# client ARGS...: lander-client in a container on the stack's network with the pki volume
# (read-only at /etc/lander/pki) and $work/other-ca (a CA of another PKI) at /other-ca.
other_ca="$work/other-ca"
rm -rf "$other_ca" && "$src/scripts/make-test-pki.sh" "$other_ca" server >/dev/null
chmod 0644 "$other_ca/ca.pem"
client() {
  timeout "$(clip 120)" docker run --rm --network "$network" -v "${project}_pki:/etc/lander/pki:ro" \
    -v "$other_ca/ca.pem:/other-ca/ca.pem:ro" -e LANDER_TOKEN --entrypoint lander-client \
    "lander-server:$tag" --server server:50051 "$@" 2>&1
}
readonly ca=/etc/lander/pki/ca.pem
play_out="$(client --tls-ca "$ca" --token-file /etc/lander/pki/client.token \
  play --policy heuristic --episodes 2 --seed 0)" || die "lander-client play failed: $play_out"
echo "$play_out"
[[ "$(grep -c '^Test Episode' <<<"$play_out")" -eq 2 ]] || die "expected 2 episode lines from play"
# refused WHAT PATTERN ARGS...: the client fails and its message matches PATTERN.
refused() {
  local what=$1 pattern=$2 out; shift 2
  if out="$(client "$@")"; then die "$what was served: $out"; fi
  grep -Eq "$pattern" <<<"$out" || die "$what failed, but not as expected ($pattern): $out"
  log "ok: $what refused: $(grep -Em1 "$pattern" <<<"$out")"
}
refused "a client without a token" UNAUTHENTICATED --tls-ca "$ca" play --episodes 1
wrong_token="wrong-$(openssl rand -hex 16)"
LANDER_TOKEN=$wrong_token refused "a client with a wrong token" UNAUTHENTICATED \
  --tls-ca "$ca" play --episodes 1
LANDER_TOKEN=$(docker run --rm -v "${project}_pki:/pki:ro" --entrypoint cat "lander-server:$tag" \
  /pki/client.token) || die "cannot read client.token from the pki volume"
export LANDER_TOKEN
refused "a plaintext client (no CA, with a token)" UNAVAILABLE play --episodes 1
refused "a client trusting another CA (with a token)" UNAVAILABLE --tls-ca /other-ca/ca.pem \
  play --episodes 1
unset LANDER_TOKEN
# Failed authentications are logged with the peer, never with the token.
for c in $(containers_of server); do
  if grep -qF "$wrong_token" <<<"$(docker logs "$c" 2>&1)"; then die "a replica logged the wrong token"; fi
done

# ---- a bounded training run over 4 session streams ---------------------------------------
# 2^19 env steps (512 PPO updates of 16 envs x 64 steps at the trainer's defaults; about 80 s on
# 2 cores): long enough for Prometheus to scrape it several times and to roll the three
# replicas (about 10 s each) in the middle; step 8 trains it a second time.
readonly train_steps=${LANDER_DOCKER_TEST_TRAIN_STEPS:-524288}
readonly streams=4
log "trainer: $train_steps env steps over $streams session streams to dns:///server:50051"
# The budget, not the solve rule, ends the run: a trainer that solves early must not end the
# run before the failover below.
LANDER_TRAIN_STEPS=$train_steps LANDER_TRAIN_STREAMS=$streams LANDER_TRAIN_RETRY_TIMEOUT=60 \
  LANDER_TRAIN_STOP_WHEN_SOLVED=false \
  timeout "$(clip 120)" "${compose_cmd[@]}" up -d --no-build --no-deps trainer || die "trainer did not start"
trainer="$(containers_of trainer)"
trainer_metrics="http://$(compose port trainer 9465)"
# metric_of URL NAME: the value of an unlabelled sample on a /metrics page ("" if absent).
metric_of() {
  curl -sf --max-time 3 "$1/metrics" | awk -v m="$2" '$1 == m {printf "%d\n", $2}'
}
trainer_metric_at_least() {
  local v; v="$(metric_of "$trainer_metrics" "$1")"; [[ -n "$v" && "$v" -ge "$2" ]]
}
trainer_alive() {
  container_exited "$trainer" && die "trainer exited early: $(docker logs --tail 5 "$trainer" 2>&1)"
  return 0
}
wait_until 120 "the trainer's first 3 updates" \
  eval 'trainer_alive && trainer_metric_at_least lander_trainer_updates_total 3'
wait_until 60 "Prometheus to scrape the trainer (DNS discovery of \`trainer\`)" \
  prom_at_least 'max(lander_trainer_updates_total{job="lander-trainer"})' 1

# ---- 3. the sessions are spread over the replicas -------------------------------------------
replica_metrics() { echo "http://$(docker port "$1" 9464 | head -n1)"; }
sessions_of() { metric_of "$(replica_metrics "$1")" lander_sessions_live; }
spread() {
  local c s line="" busy=0 total=0
  for c in $(containers_of server); do
    s="$(sessions_of "$c")"; s=${s:-0}
    line+=" $(docker inspect -f '{{.Name}}' "$c" | sed 's|^/||')=$s"
    total=$((total + s)); ((s > 0)) && busy=$((busy + 1))
  done
  echo "$busy $total$line"
}
# Once solved, the trainer also opens one vector of validation envs ($streams more sessions)
# for a moment every 25 updates; wait for a reading without it.
training_sessions_only() {
  read -r busy total placement <<<"$(spread 2>/dev/null)"
  ((total == streams))
}
wait_until 60 "exactly the trainer's $streams training sessions on the replicas" \
  training_sessions_only
log "sessions per replica:$placement"
((busy >= 2)) || die "all $streams session streams landed on one replica ($placement);" \
  "round-robin over dns:///server:50051 should spread them"
log "ok: $streams sessions on $busy replicas"

# ---- 4. every replica rolled, one by one, in the middle of the run --------------------------
# docs/docker.md's roll for the same image: each replica in turn gets SIGTERM (docker stop); it
# drains, its replies say so, and each of the trainer's envs there is rebuilt on a replica that
# is left (a move) before it exits; it is started again, and the next one is stopped only once
# it is healthy. No iteration is dropped (lander_trainer_env_failures_total stays 0); step 8
# shows that no step was lost either.
trainer_metric() { local v; v="$(metric_of "$trainer_metrics" "$1")"; echo "${v:-0}"; }
before="$(trainer_metric lander_trainer_updates_total)"
moved=0
for c in $(containers_of server); do
  name="$(docker inspect -f '{{.Name}}' "$c" | sed 's|^/||')"
  held="$(sessions_of "$c")"
  rebuilds="$(trainer_metric lander_trainer_env_rebuilds_total)"
  updates="$(trainer_metric lander_trainer_updates_total)"
  log "rolling $name (${held:-0} sessions) at update $updates"
  timeout "$(clip 60)" docker stop -t 10 "$c" >/dev/null || die "docker stop $name failed"
  if [[ "${held:-0}" -gt 0 ]]; then
    wait_until 120 "the trainer to move its envs off $name (lander_trainer_env_rebuilds_total)" \
      eval "trainer_alive && trainer_metric_at_least lander_trainer_env_rebuilds_total $((rebuilds + 1))"
    moved=$((moved + 1))
  fi
  timeout "$(clip 60)" docker start "$c" >/dev/null || die "docker start $name failed"
  wait_until 90 "$name to be back and healthy (3 healthy replicas)" all_servers_healthy 3
  wait_until 120 "the trainer to carry on (2 more updates) after rolling $name" \
    eval "trainer_alive && trainer_metric_at_least lander_trainer_updates_total $((updates + 2))"
done
((moved >= 1)) || die "no rolled replica held one of the trainer's sessions"
read -r _ _ placement <<<"$(spread 2>/dev/null)"
failures="$(metric_of "$trainer_metrics" lander_trainer_env_failures_total)"
[[ "$failures" == 0 ]] || die "the trainer re-made its envs ($failures env failures) instead of moving them"
log "ok: 3 replicas rolled; the trainer moved its envs $(trainer_metric lander_trainer_env_rebuilds_total)" \
  "time(s) off $moved of them, update $before -> $(trainer_metric lander_trainer_updates_total);" \
  "sessions now:$placement"

# ---- 5. the bounded run ends by itself ----------------------------------------------
wait_until 600 "the trainer to spend its budget of $train_steps steps and exit" container_exited "$trainer"
trainer_rc="$(docker inspect -f '{{.State.ExitCode}}' "$trainer")"
docker logs --tail 3 "$trainer" 2>&1
[[ "$trainer_rc" -eq 0 ]] || die "trainer exited with $trainer_rc"
out="$(docker run --rm -v "${project}_runs:/runs:ro" --entrypoint bash "lander-trainer:$tag" -c \
  'cd /runs/compose && stat -c "%n %s" checkpoint.bin episodes.csv updates.csv training.png')" ||
  die "the trainer's run folder lacks files: $out"
log "ok: run folder in the runs volume: $(tr '\n' ' ' <<<"$out")"

# ---- 6. what Prometheus scraped (range queries: the trainer has exited by now) --------------
expect() {  # expect QUERY MIN WHAT
  local v; v="$(prom_value "$1")"
  [[ -n "$v" ]] || die "Prometheus has no sample for $3: $1"
  python3 -c "import sys; sys.exit(0 if float('$v') >= float('$2') else 1)" ||
    die "$3: $1 = $v, expected >= $2"
  log "ok: $3 ($1 = $v)"
}
t='{job="lander-trainer"}'
s='{job="lander-server"}'
expect "max(max_over_time(lander_trainer_updates_total$t[1h]))" 10 "trainer updates"
expect "max(max_over_time(lander_trainer_episodes_total$t[1h]))" 10 "trainer episodes"
# Gauges start at 0: a non-zero value proves a real observation was exported.
for m in episode_return episode_return_mean100 policy_loss entropy; do
  expect "max(max_over_time(abs(lander_trainer_$m$t)[1h:5s]))" 1e-9 "trainer $m"
done
expect "max(max_over_time(lander_trainer_value_loss$t[1h]))" 1e-9 "trainer value_loss"
expect "max(max_over_time(lander_trainer_env_rebuilds_total$t[1h]))" 1 "trainer env rebuilds (the rolled replicas)"
expect "sum(max_over_time(lander_env_steps_total$s[1h]))" "$((train_steps / 2))" "server env steps"
expect "sum(max_over_time(lander_episodes_total$s[1h]))" 100 "server episodes"
expect "count(max_over_time(lander_env_steps_total$s[1h]) > 0)" 2 "replicas that stepped envs"
expect "count(max_over_time(lander_sessions_live$s[1h]) > 0)" 2 "replicas that held sessions"

# ---- 7. the final metrics outlive the trainer (Pushgateway) ---------------------------------
# Its pull target is gone with the container, so Prometheus marks that series stale; what the
# trainer pushed at the end (job="lander-train", kept by honor_labels) stays queryable.
pulled='lander_trainer_episode_return_mean100{job="lander-trainer"}'
pushed='lander_trainer_episode_return_mean100{job="lander-train"}'
final_row="$(docker run --rm -v "${project}_runs:/runs:ro" --entrypoint bash "lander-trainer:$tag" \
  -c 'tail -n 1 /runs/compose/episodes.csv')" || die "cannot read the trainer's episodes.csv"
final_mean="$(cut -d, -f5 <<<"$final_row")"
[[ -n "$final_mean" ]] || die "no final mean100 in the trainer's episodes.csv ($final_row)"
pull_series_gone() { [[ -z "$(prom_value "$pulled")" ]]; }
pushed_is_final() {
  local v; v="$(prom_value "$pushed")" || return 1
  [[ -n "$v" ]] && python3 -c "import sys; v, f = float('$v'), float('$final_mean')
sys.exit(0 if abs(v - f) <= 1e-3 * max(1.0, abs(f)) else 1)"
}
wait_until 60 "the trainer's pulled series to go stale now that it has exited" pull_series_gone
wait_until 60 "Prometheus to hold the final mean return ($final_mean, episodes.csv) from the Pushgateway" \
  pushed_is_final
log "ok: after the trainer exited, $pushed = $(prom_value "$pushed") (episodes.csv: $final_mean)"

# ---- 8. the roll lost no step ---------------------------------------------------------------
# The same run (the trainer container's own arguments, another output folder, no metrics) made
# again in a one-off container on the undisturbed stack: the replicas run the same build, and
# the envs are deterministic, so a run that lost or repeated nothing is the same run.
reference_args="$(docker inspect -f '{{json .Config.Cmd}}' "$trainer" | python3 -c 'import json, sys
args = [a for a in json.load(sys.stdin)
        if not a.startswith(("--output=", "--metrics=", "--pushgateway="))]
print("\n".join(args + ["--output=/home/lander/runs/undisturbed", "--metrics=off"]))')" ||
  die "cannot read the trainer container's arguments"
mapfile -t reference_args <<<"$reference_args"
log "the undisturbed run: lander-train ${reference_args[*]}"
timeout "$(clip 600)" docker run --rm --network "$network" -v "${project}_pki:/etc/lander/pki:ro" \
  -v "${project}_runs:/home/lander/runs" "lander-trainer:$tag" "${reference_args[@]}" \
  >"$work/undisturbed.log" 2>&1 || { tail -n 20 "$work/undisturbed.log"; die "the undisturbed run failed"; }
tail -n 2 "$work/undisturbed.log"
same="$(docker run --rm -v "${project}_runs:/runs:ro" --entrypoint bash "lander-trainer:$tag" -c '
  cd /runs && for f in episodes.csv updates.csv validations.csv; do
    cmp compose/$f undisturbed/$f || exit 1; done
  for f in checkpoint.bin best.bin; do lander-train compare compose/$f undisturbed/$f || exit 1; done
  wc -l < compose/episodes.csv' 2>&1)" ||
  die "the rolled run differs from the undisturbed one: $same"
log "ok: the rolled run equals the undisturbed one: episodes.csv ($(tail -n 1 <<<"$same") lines)," \
  "updates.csv, validations.csv byte-identical; checkpoint.bin and best.bin match"

failed=0
