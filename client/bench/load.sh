#!/usr/bin/env bash
# Copyright 2026 The Lunar Lander Service Authors.
#
# The load figures of docs/robustness.md, side by side in one run: the in-process 2-thread
# figure of `lander-sim bench`, then `lander-client load` against one lander-server (2 physics
# workers, loopback) at 1,000 sessions x 1 env, the same with GetSpec for Step (the RPC floor:
# no physics) and at 100 sessions x 100 envs (10,000 live envs), and the targets: 0 errors,
# server throughput at 1,000 sessions >= 0.8 x in-process, 10,000 live envs <= 1.2 GiB RSS.
# Exits 1 if a target is missed. --json FILE also writes the figures there (written whether
# or not the targets are met; scripts/headline.sh reads it).
#   client/bench/load.sh [--build-dir build] [--seconds 20] [--json FILE]
#   (build dir relative to the repo)
set -euo pipefail
cd "$(dirname "$0")/../.."

build_dir=build
seconds=20
json=
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build-dir) build_dir=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --json) json=$2; shift 2 ;;
    -h|--help) sed -n '3,12p' "$0"; exit 0 ;;
    *) echo "load.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
server_bin=$build_dir/server/lander-server
client_bin=$build_dir/client/lander-client
sim_bin=$build_dir/server/sim/lander-sim
for bin in "$server_bin" "$client_bin" "$sim_bin"; do
  [[ -x $bin ]] || { echo "load.sh: $bin not built (cmake --build $build_dir)" >&2; exit 1; }
done

work=$(mktemp -d)
server_pid=
cleanup() {
  if [[ -n $server_pid ]]; then kill -TERM "$server_pid" 2>/dev/null || true; wait "$server_pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

# Starts lander-server on free loopback ports; sets grpc_address and metrics_address.
start_server() {
  "$server_bin" --listen 127.0.0.1:0 --metrics 127.0.0.1:0 --workers 2 --log-level warn \
    --max-envs 20000 --max-envs-per-client 0 --max-batch 1024 >"$work/ready" &
  server_pid=$!
  for _ in $(seq 100); do
    grpc_address=$(sed -n 's/^lander-server listening grpc=\([^ ]*\) .*/\1/p' "$work/ready")
    metrics_address=$(sed -n 's/^lander-server listening grpc=[^ ]* metrics=\([^ ]*\)$/\1/p' "$work/ready")
    [[ -n $grpc_address ]] && return 0
    kill -0 "$server_pid" 2>/dev/null || { echo "load.sh: lander-server exited" >&2; exit 1; }
    sleep 0.1
  done
  echo "load.sh: lander-server printed no ready line" >&2
  exit 1
}

stop_server() {
  kill -TERM "$server_pid"
  wait "$server_pid"
  server_pid=
}

echo "== in-process: lander-sim bench --threads 2"
"$sim_bin" bench --threads 2 --seconds 3 | tee "$work/sim.txt"
in_process=$(sed -n 's/^(c) env step on 2 threads.* \([0-9]\+\) steps\/s.*/\1/p' "$work/sim.txt")

failed=0
# run_load NAME SESSIONS ENVS [LOAD FLAG...]: a fresh server per case, so each RSS figure is
# its own.
run_load() {
  local name=$1 sessions=$2 envs=$3
  shift 3
  echo
  echo "== $name: lander-client load --sessions $sessions --envs $envs --seconds $seconds $*"
  start_server
  local rc=0
  "$client_bin" --server "$grpc_address" load --sessions "$sessions" --envs "$envs" \
    --seconds "$seconds" --connections 4 --metrics "$metrics_address" "$@" \
    | tee "$work/$name.txt" || rc=$?
  # A failed request or stream is a figure (exit 1); a client killed by a signal is a crash.
  if ((rc >= 128)); then
    echo "load.sh: lander-client died (exit $rc)" >&2
    exit "$rc"
  fi
  ((rc == 0)) || failed=1
  stop_server
}
run_load s1000 1000 1
# The same 1,000 streams and round trips with GetSpec in place of Step: no physics at all, so
# its rate bounds what any server could do at one request per env on this machine.
run_load floor1000 1000 1 --request spec
run_load s100x100 100 100

rate_1000=$(sed -n 's/^env steps\/s: \([0-9]\+\).*/\1/p' "$work/s1000.txt")
floor_1000=$(sed -n 's/^env steps\/s: \([0-9]\+\).*/\1/p' "$work/floor1000.txt")
peak_mib=$(sed -n 's/^server peak RSS \([0-9.]\+\) MiB.*/\1/p' "$work/s100x100.txt")
peak_envs=$(sed -n 's/^server during (peak envs.*envs *\([0-9]\+\) .*/\1/p' "$work/s100x100.txt")
rate_100x100=$(sed -n 's/^env steps\/s: \([0-9]\+\).*/\1/p' "$work/s100x100.txt")
p99_1000=$(sed -n 's/^step requests: .* p99 \([0-9]\+\) us.*/\1/p' "$work/s1000.txt")
if [[ -n $json ]]; then
  # Empty figures become null, so a reader can tell "not measured" from zero.
  num() { [[ -n $1 ]] && echo "$1" || echo null; }
  printf '{"seconds": %s, "in_process_2_threads_steps_per_s": %s, "errors": %s,\n' \
    "$seconds" "$(num "$in_process")" "$failed" >"$json"
  printf ' "s1000_env_steps_per_s": %s, "s1000_step_p99_us": %s,\n' \
    "$(num "$rate_1000")" "$(num "$p99_1000")" >>"$json"
  printf ' "floor1000_round_trips_per_s": %s, "s100x100_env_steps_per_s": %s,\n' \
    "$(num "$floor_1000")" "$(num "$rate_100x100")" >>"$json"
  printf ' "s100x100_peak_rss_mib": %s, "s100x100_peak_envs": %s}\n' \
    "$(num "$peak_mib")" "$(num "$peak_envs")" >>"$json"
fi
echo
echo "== targets"
awk -v r="$rate_1000" -v i="$in_process" -v m="$peak_mib" -v e="$peak_envs" -v f="$failed" \
    -v fl="$floor_1000" '
  BEGIN {
    ratio = (i > 0) ? r / i : 0
    printf "errors at 1,000 and 100x100 sessions: %s (target 0)\n", (f ? "SOME (see above)" : "0")
    printf "1,000 sessions: %d env steps/s = %.2f x in-process 2-thread %d (target >= 0.80): %s\n",
           r, ratio, i, ((ratio >= 0.8) ? "met" : "MISSED")
    printf "  RPC floor, the same 1,000 streams with no physics: %d round trips/s = %.2f x " \
           "in-process; steps reach %.2f x the floor\n", fl, (i > 0) ? fl / i : 0, \
           (fl > 0) ? r / fl : 0
    printf "%d live envs: peak RSS %.1f MiB (target <= 1228.8 MiB = 1.2 GiB): %s\n",
           e, m, (m <= 1228.8) ? "met" : "MISSED"
    exit (f || ratio < 0.8 || m > 1228.8) ? 1 : 0
  }'
