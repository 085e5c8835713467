#!/usr/bin/env bash
# The README's main job. On a fresh Debian bookworm machine (as root, or with sudo) it installs
# what the build needs, builds, starts lander-server on loopback, trains the lander against it
# with the `fast` PPO preset until it is solved (mean of the last 100 returns >= 200) and
# through the selection phase after it, then plays the article's test of the kept policy
# (best.bin: 10 sampled test episodes, three of them recorded as landing.gif), summarises 100
# more episodes in each mode (sampled and deterministic), and ends with a line that says
# whether the policy reaches the quality bar (scripts/policy-test.sh). The run's folder (runs/<time>/) keeps best.bin,
# checkpoint.bin, episodes.csv, updates.csv, validations.csv, training.png, landing.gif and the
# server's log. Extra arguments go to `lander-train train` (e.g. --preset article,
# --continuous, --seed 3); LANDER_PORT / LANDER_METRICS_PORT / LANDER_TRAIN_METRICS_PORT move
# the ports (defaults 50051, 9464, 9465, all on 127.0.0.1).
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh --build-only

BUILD_DIR=${BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD_DIR" -j"$(nproc)" --target lander-server lander-client lander-train

port=${LANDER_PORT:-50051}
server_addr=127.0.0.1:$port
run_dir=runs/$(date +%Y%m%d-%H%M%S)
mkdir -p "$run_dir"

"$BUILD_DIR/server/lander-server" --listen "$server_addr" \
  --metrics "127.0.0.1:${LANDER_METRICS_PORT:-9464}" >"$run_dir/server.out" 2>"$run_dir/server.log" &
server_pid=$!
trap 'kill -TERM "$server_pid" 2>/dev/null; wait "$server_pid" 2>/dev/null || true' EXIT

# Its ready line, not a health check: a server somebody else left on the port would answer
# one, while ours exits (the port is taken) and says so in its log.
for _ in $(seq 1 100); do
  if grep -q '^lander-server listening' "$run_dir/server.out"; then break; fi
  if ! kill -0 "$server_pid" 2>/dev/null; then
    echo "run.sh: lander-server exited; its log:" >&2
    cat "$run_dir/server.log" >&2
    exit 1
  fi
  sleep 0.1
done
echo "run.sh: lander-server is serving on $server_addr (log: $run_dir/server.log)"

"$BUILD_DIR/trainer/lander-train" train --server "$server_addr" --output "$run_dir" \
  --metrics "127.0.0.1:${LANDER_TRAIN_METRICS_PORT:-9465}" "$@"

# best.bin is the policy the selection phase kept; a run that never solved has only its last
# state. The article's test of it, the 100-episode summaries in both modes and the verdict
# (the last line) come from scripts/policy-test.sh.
policy="$run_dir/best.bin"
solved=()
[[ -f "$policy" ]] || { policy="$run_dir/checkpoint.bin"; solved=(--not-solved); }
echo "run.sh: results in $run_dir (best.bin, checkpoint.bin, episodes.csv, updates.csv," \
  "validations.csv, exam.csv, candidates/, training.png, landing.gif)"
bash scripts/policy-test.sh --build "$BUILD_DIR" --server "$server_addr" --checkpoint "$policy" \
  --record "$run_dir/landing.gif" "${solved[@]}"
