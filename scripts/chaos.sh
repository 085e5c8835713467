#!/usr/bin/env bash
# Copyright 2026 The Lunar Lander Service Authors.
#
# Chaos run of issue 17: `lander-train train` (fast preset, a fixed seed) against 3
# lander-server replicas on loopback while a loop kills (-9) or SIGTERMs a random replica and
# restarts it on the same port every --min-interval..--max-interval seconds; then the same
# training undisturbed. Passes iff
#   - at least --min-faults faults hit the disturbed run,
#   - it never fell back to re-making its envs (env_failures=0 in summary.txt),
#   - episodes.csv, updates.csv and validations.csv are byte-identical to the undisturbed
#     run's, and checkpoint.bin and best.bin hold the same networks, optimiser state, counters
#     and history (`lander-train compare`: wall-clock fields aside).
# Prints the fault count, the rebuild counts and the result; exits 1 on any difference, 2 on
# bad arguments. Bounded by --time-limit (each training run) and stops everything it started.
#   scripts/chaos.sh [--build-dir build] [--out DIR] [--seed 7] [--min-faults 20]
#                    [--min-interval 2] [--max-interval 5] [--time-limit 900]
#                    [-- extra lander-train train flags, e.g. --steps 60000]
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=build out='' seed=7 min_faults=20 min_interval=2 max_interval=5 time_limit=900
extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build-dir) build_dir=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --min-faults) min_faults=$2; shift 2 ;;
    --min-interval) min_interval=$2; shift 2 ;;
    --max-interval) max_interval=$2; shift 2 ;;
    --time-limit) time_limit=$2; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    -h|--help) sed -n '3,17p' "$0"; exit 0 ;;
    *) echo "chaos.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
awk -v a="$min_interval" -v b="$max_interval" -v t="$time_limit" \
  'BEGIN { exit !(a > 0 && b >= a && t > 0 && t <= 86400) }' ||
  { echo "chaos.sh: need 0 < --min-interval <= --max-interval, 0 < --time-limit <= 86400" >&2
    exit 2; }
server_bin=$build_dir/server/lander-server
train_bin=$build_dir/trainer/lander-train
for bin in "$server_bin" "$train_bin"; do
  [[ -x $bin ]] || { echo "chaos.sh: $bin not built (cmake --build $build_dir)" >&2; exit 2; }
done
out=${out:-$(mktemp -d)}
mkdir -p "$out"
rm -rf "$out/disturbed" "$out/undisturbed"

# Three free loopback ports, kept across restarts (a replica comes back where it was).
mapfile -t ports < <(python3 -c '
import socket
socks = [socket.socket() for _ in range(3)]
for s in socks:
    s.bind(("127.0.0.1", 0))
print("\n".join(str(s.getsockname()[1]) for s in socks))')
pids=(0 0 0)
train_pid=0

cleanup() {
  local pid
  for pid in "${pids[@]}" "$train_pid"; do
    ((pid > 0)) && kill -KILL "$pid" 2>/dev/null || true
  done
  wait 2>/dev/null || true
}
trap cleanup EXIT

start_replica() {  # $1: replica index
  local i=$1 ready=$out/replica$1.ready
  : >"$ready"
  "$server_bin" --listen "127.0.0.1:${ports[i]}" --metrics 127.0.0.1:0 --workers 1 \
    --grace-period 3 --log-level warn >"$ready" 2>>"$out/replica$i.log" &
  pids[i]=$!
  for _ in $(seq 150); do
    grep -q '^lander-server listening' "$ready" && return 0
    kill -0 "${pids[i]}" 2>/dev/null || break
    sleep 0.1
  done
  echo "chaos.sh: replica $i (port ${ports[i]}) did not start; see $out/replica$i.log" >&2
  exit 1
}

train() {  # $1: output folder
  "$train_bin" train --preset fast --seed "$seed" --metrics off --no-plot \
    --progress-every 30 --output "$1" \
    --server "127.0.0.1:${ports[0]}" --server "127.0.0.1:${ports[1]}" \
    --server "127.0.0.1:${ports[2]}" "${extra[@]}" >"$1.log" 2>&1
}

# One fault: a random replica gets SIGKILL or SIGTERM (a drain: its clients move away), is
# reaped, and starts again on its port.
kills=0 terms=0
fault() {
  local i=$((RANDOM % 3)) signal=KILL
  ((RANDOM % 2)) && signal=TERM
  kill -"$signal" "${pids[i]}" 2>/dev/null || true
  wait "${pids[i]}" 2>/dev/null || true
  if [[ $signal == KILL ]]; then kills=$((kills + 1)); else terms=$((terms + 1)); fi
  start_replica "$i"
}

for i in 0 1 2; do start_replica "$i"; done
echo "chaos.sh: replicas on ports ${ports[*]}, seed $seed, train flags: ${extra[*]:-(none)}," \
  "faults every ${min_interval}-${max_interval} s, output in $out"

start=$SECONDS
train "$out/disturbed" &
train_pid=$!
timed_out=0
while kill -0 "$train_pid" 2>/dev/null; do
  sleep "$(awk -v a="$min_interval" -v b="$max_interval" -v r="$RANDOM" \
    'BEGIN { printf "%.2f", a + (b - a) * r / 32767 }')"
  kill -0 "$train_pid" 2>/dev/null || break
  if ((SECONDS - start > time_limit)); then timed_out=1; kill -KILL "$train_pid"; break; fi
  fault
done
disturbed_rc=0
wait "$train_pid" || disturbed_rc=$?
train_pid=0
disturbed_seconds=$((SECONDS - start))

start=$SECONDS
undisturbed_rc=0
train "$out/undisturbed" &
train_pid=$!
wait "$train_pid" || undisturbed_rc=$?
train_pid=0
undisturbed_seconds=$((SECONDS - start))

summary() { sed -n "s/.*\b$2=\([^ ]*\).*/\1/p" "$out/$1/summary.txt" 2>/dev/null | head -1; }
failures=()
((timed_out == 0)) || failures+=("the disturbed run passed --time-limit $time_limit s")
((disturbed_rc == 0)) || failures+=("the disturbed run exited $disturbed_rc (see $out/disturbed.log)")
((undisturbed_rc == 0)) || failures+=("the undisturbed run exited $undisturbed_rc")
faults=$((kills + terms))
((faults >= min_faults)) || failures+=("only $faults faults hit the run (--min-faults $min_faults)")
[[ $(summary disturbed env_failures) == 0 ]] ||
  failures+=("the disturbed run re-made its envs $(summary disturbed env_failures) time(s)")
for f in episodes.csv updates.csv validations.csv; do
  [[ -e $out/disturbed/$f || -e $out/undisturbed/$f ]] || continue
  cmp -s "$out/disturbed/$f" "$out/undisturbed/$f" || failures+=("$f differs")
done
for f in checkpoint.bin best.bin; do
  [[ -e $out/disturbed/$f || -e $out/undisturbed/$f ]] || continue
  "$train_bin" compare "$out/disturbed/$f" "$out/undisturbed/$f" >"$out/compare-$f.txt" 2>&1 ||
    failures+=("$f: $(cat "$out/compare-$f.txt")")
done

echo "chaos.sh: faults=$faults (kill -9: $kills, SIGTERM: $terms) in ${disturbed_seconds} s" \
  "(undisturbed run ${undisturbed_seconds} s)"
echo "chaos.sh: env_rebuilds=$(summary disturbed env_rebuilds)" \
  "(moves off a draining replica: $(summary disturbed env_rebuild_moves))" \
  "env_replayed_steps=$(summary disturbed env_replayed_steps)" \
  "env_rebuild_failures=$(summary disturbed env_rebuild_failures)" \
  "env_failures=$(summary disturbed env_failures) env_steps=$(summary disturbed env_steps)" \
  "episodes=$(summary disturbed episodes) solved=$(summary disturbed solved)"
if ((${#failures[@]} > 0)); then
  printf 'chaos.sh: FAILED: %s\n' "${failures[@]}"
  exit 1
fi
echo "chaos.sh: PASSED: episodes.csv, updates.csv, validations.csv byte-identical;" \
  "checkpoint.bin and best.bin match"
