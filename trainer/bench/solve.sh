#!/usr/bin/env bash
# Copyright 2026 The Lunar Lander Service Authors.
#
# The solve benchmark: for each seed, start a fresh lander-server on loopback, train with
# lander-train against it until solved (or out of budget) and through the selection phase that
# follows, then evaluate the policy training kept (best.bin; checkpoint.bin if the run never
# solved) for 100 deterministic episodes on the same server. Prints one row per seed and a
# summary: steps, episodes and wall-clock to the solve, the run's total (selection included),
# and the evaluation.
#
#   trainer/bench/solve.sh [--build DIR] [--preset fast|article] [--continuous]
#                          [--seeds "1 2 3 4 5"] [--out DIR] [--eval-episodes 100]
#                          [-- extra lander-train flags]
#
# --continuous trains on LunarLanderContinuous-v3 (fast preset, with its continuous defaults).
# Budgets are lander-train's preset defaults (fast: 1M env steps; article: 3,000 episodes)
# unless the extra flags say otherwise. Needs a build with lander-server and lander-train.
set -euo pipefail

root=$(cd "$(dirname "$0")/../.." && pwd)
build="$root/build"
preset=fast
variant=()
seeds="1 2 3 4 5"
out=""
eval_episodes=100
extra=()
while (($#)); do
  case "$1" in
    --build) build=$2; shift 2 ;;
    --preset) preset=$2; shift 2 ;;
    --continuous) variant=(--continuous); shift ;;
    --seeds) seeds=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --eval-episodes) eval_episodes=$2; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) echo "unknown argument $1 (see the header of $0)" >&2; exit 2 ;;
  esac
done
server_bin="$build/server/lander-server"
train_bin="$build/trainer/lander-train"
for b in "$server_bin" "$train_bin"; do
  [[ -x "$b" ]] || { echo "missing $b: build first (cmake --build $build)" >&2; exit 2; }
done
out=${out:-$(mktemp -d /tmp/lander-solve-XXXXXX)}
mkdir -p "$out"

server_pid=""
stop_server() {
  if [[ -n "$server_pid" ]]; then
    kill "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
    server_pid=""
  fi
}
trap stop_server EXIT

# Starts lander-server on ephemeral loopback ports and sets $address from its ready line.
start_server() {
  local log="$1"
  "$server_bin" --listen 127.0.0.1:0 --metrics 127.0.0.1:0 >"$log.out" 2>"$log.err" &
  server_pid=$!
  for _ in $(seq 1 150); do
    if grep -q '^lander-server listening' "$log.out" 2>/dev/null; then
      address=$(sed -n 's/^lander-server listening grpc=\([^ ]*\) .*/\1/p' "$log.out")
      return 0
    fi
    sleep 0.1
  done
  echo "lander-server did not start; see $log.err" >&2
  exit 1
}

field() { sed -n "s/.*\b$1=\([^ ]*\).*/\1/p" "$2"; }

printf "%s preset%s, %s deterministic eval episodes, machine: %s cores (%s)\n" "$preset" \
  "${variant:+, continuous}" "$eval_episodes" "$(nproc)" \
  "$(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -1)"
printf "%-5s %-7s %9s %11s %7s | %11s %7s %10s | %20s\n" seed solved episodes "env steps" \
  "wall s" "total steps" "total s" "best val" "eval mean +- std"
rows="$out/rows.txt"
: >"$rows"
for seed in $seeds; do
  dir="$out/seed-$seed"
  mkdir -p "$dir"
  start_server "$dir/server"
  "$train_bin" train --server "$address" --preset "$preset" --seed "$seed" "${variant[@]}" \
    --output "$dir" --metrics off --progress-every 10 "${extra[@]}" \
    >"$dir/train.log" 2>"$dir/train.err"
  policy="$dir/best.bin"
  [[ -f "$policy" ]] || policy="$dir/checkpoint.bin"
  "$train_bin" eval --server "$address" --checkpoint "$policy" \
    --episodes "$eval_episodes" --deterministic >"$dir/eval.log" 2>"$dir/eval.err"
  stop_server
  s="$dir/summary.txt"
  solved=$(field solved "$s")
  if [[ "$solved" == 1 ]]; then
    episodes=$(field solved_at_episode "$s")
    steps=$(field solved_at_env_steps "$s")
  else
    episodes=$(field episodes "$s")
    steps=$(field env_steps "$s")
  fi
  wall=$(field solved_at_wall_seconds "$s")
  [[ "$solved" == 1 ]] || wall=$(field wall_seconds "$s")
  total_steps=$(field env_steps "$s")
  total_wall=$(field wall_seconds "$s")
  best=$(field best_validation "$s")
  [[ -z "$best" ]] || best=$(printf "%.1f" "$best")
  total_episodes=$(field episodes "$s")
  eval_line=$(tail -1 "$dir/eval.log")
  eval_mean=$(sed -n 's/.*episodes: \([-0-9.]*\) +- \([0-9.]*\).*/\1/p' <<<"$eval_line")
  eval_std=$(sed -n 's/.*episodes: \([-0-9.]*\) +- \([0-9.]*\).*/\2/p' <<<"$eval_line")
  printf "%-5s %-7s %9s %11s %7.1f | %11s %7.1f %10s | %12.1f +- %5.1f\n" "$seed" \
    "$([[ $solved == 1 ]] && echo yes || echo no)" "$episodes" "$steps" "$wall" "$total_steps" \
    "$total_wall" "${best:--}" "$eval_mean" "$eval_std"
  echo "$seed $solved $episodes $steps $wall $eval_mean $total_episodes $total_wall" >>"$rows"
done

awk -v preset="$preset" '
  function median(a, n,   i, j, t) {
    for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }
    return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
  }
  { n++; solved += $2; steps[n] = $4; wall[n] = $5; ev[n] = $6; evsum += $6;
    if ($4 > worst) worst = $4; eps += $7; wallsum += $8; total[n] = $8 }
  END {
    printf "solved %d/%d; env steps to solve: median %d, worst %d; wall-clock to solve: median " \
           "%.1f s (whole run, selection included: median %.1f s); eval mean (all seeds) %.1f\n",
           solved, n, median(steps, n), worst, median(wall, n), median(total, n), evsum / n
    if (eps > 0) printf "wall-clock per 1,000 episodes: %.1f s\n", 1000 * wallsum / eps
  }' "$rows"
echo "runs, logs and plots: $out"
