#!/usr/bin/env bash
# Copyright 2026 The Lunar Lander Service Authors.
#
# Starts a lander-server on a free loopback port with N physics workers, runs
# `lander-client bench --workers N` against it (remote and in-process side by side), and stops
# the server. Extra arguments go to the bench, e.g.:
#   client/bench/run_bench.sh --build-dir build --workers 2 -- --seconds 2 --json bench.json
# With --fairness it runs `lander-client fairness` instead (docs/fair-sharing.md), against a
# server whose quotas hold the neighbour's 4,096 envs (--max-envs 8192
# --max-envs-per-client 4096).
set -euo pipefail

build_dir=build
workers=$(nproc)
fairness=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build-dir) build_dir=$2; shift 2 ;;
    --workers) workers=$2; shift 2 ;;
    --fairness) fairness=1; shift ;;
    --) shift; break ;;
    -h|--help) sed -n '3,10p' "$0"; exit 0 ;;
    *) echo "run_bench.sh: unknown argument $1 (bench flags go after --)" >&2; exit 2 ;;
  esac
done
server_bin=$build_dir/server/lander-server
client_bin=$build_dir/client/lander-client
for bin in "$server_bin" "$client_bin"; do
  [[ -x $bin ]] || { echo "run_bench.sh: $bin not built (cmake --build $build_dir)" >&2; exit 1; }
done

server_flags=()
((fairness)) && server_flags=(--max-envs 8192 --max-envs-per-client 4096)
ready=$(mktemp)
"$server_bin" --listen 127.0.0.1:0 --metrics "" --workers "$workers" --log-level warn \
  "${server_flags[@]}" >"$ready" &
server_pid=$!
trap 'kill -TERM $server_pid 2>/dev/null; wait $server_pid 2>/dev/null; rm -f "$ready"' EXIT
address=
for _ in $(seq 100); do
  address=$(sed -n 's/^lander-server listening grpc=\([^ ]*\) .*/\1/p' "$ready")
  [[ -n $address ]] && break
  kill -0 $server_pid 2>/dev/null || { echo "run_bench.sh: lander-server exited" >&2; exit 1; }
  sleep 0.1
done
[[ -n $address ]] || { echo "run_bench.sh: lander-server printed no ready line" >&2; exit 1; }
if ((fairness)); then
  "$client_bin" --server "$address" --client-id fairness fairness "$@"
else
  "$client_bin" --server "$address" bench --workers "$workers" "$@"
fi
