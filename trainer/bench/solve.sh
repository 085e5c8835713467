#!/usr/bin/env bash
# Copyright 2026 The Lunar Lander Service Authors.
#
# The solve benchmark: for each variant (discrete, continuous) and seed, start a fresh
# lander-server on loopback, train with lander-train against it until solved (or out of
# budget) and through the selection phase that follows, then evaluate the policy training kept
# (best.bin; checkpoint.bin if the run never solved) for 100 sampled episodes (the article's
# test protocol, at the policy's eval temperature) and 100 deterministic ones on the same
# server, and for 100 more sampled at temperature 1 (the network's own distribution, the same
# landers). Prints one row per seed and a summary per variant, under a line naming the machine
# (CPU model, cores, load):
#
#   seed, solved, env steps and wall-clock to the solve, whole-run env steps and wall-clock
#   (selection included), best validation score, then for the kept policy: the sampled mean,
#   how many of the sampled episodes scored >= 200, the worst sampled episode, the
#   deterministic mean, and the mean and episodes >= 200 at temperature 1.
#
#   trainer/bench/solve.sh [--build DIR] [--preset fast|article] [--variants "discrete continuous"]
#                          [--continuous] [--seeds "101 ... 110"] [--out DIR]
#                          [--eval-episodes 100] [--local] [--jobs N]
#                          [-- extra lander-train train flags]
#
# --continuous is --variants continuous. --local trains and evaluates in-process (no server;
# the same episodes as against a server, for tuning); --jobs runs that many seeds at once
# (wall-clock figures then share the cores). Budgets are lander-train's preset defaults (fast:
# 1M env steps; article: 3,000 episodes) unless the extra flags say otherwise. Needs a build
# with lander-server and lander-train.
set -euo pipefail

root=$(cd "$(dirname "$0")/../.." && pwd)
build="$root/build"
preset=fast
variants="discrete continuous"
seeds="101 102 103 104 105 106 107 108 109 110"
out=""
eval_episodes=100
local_mode=0
jobs=1
extra=()
while (($#)); do
  case "$1" in
    --build) build=$2; shift 2 ;;
    --preset) preset=$2; shift 2 ;;
    --variants) variants=$2; shift 2 ;;
    --continuous) variants=continuous; shift ;;
    --seeds) seeds=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --eval-episodes) eval_episodes=$2; shift 2 ;;
    --local) local_mode=1; shift ;;
    --jobs) jobs=$2; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) echo "unknown argument $1 (see the header of $0)" >&2; exit 2 ;;
  esac
done
[[ "$preset" == fast ]] || [[ "$variants" == discrete ]] || variants=discrete  # article: discrete only
server_bin="$build/server/lander-server"
train_bin="$build/trainer/lander-train"
for b in "$server_bin" "$train_bin"; do
  [[ -x "$b" ]] || { echo "missing $b: build first (cmake --build $build)" >&2; exit 2; }
done
out=${out:-$(mktemp -d /tmp/lander-solve-XXXXXX)}
mkdir -p "$out"

# Starts lander-server on ephemeral loopback ports; prints its address, its pid on line 2.
start_server() {
  local log="$1"
  "$server_bin" --listen 127.0.0.1:0 --metrics 127.0.0.1:0 >"$log.out" 2>"$log.err" &
  local pid=$!
  for _ in $(seq 1 150); do
    if grep -q '^lander-server listening' "$log.out" 2>/dev/null; then
      sed -n 's/^lander-server listening grpc=\([^ ]*\) .*/\1/p' "$log.out"
      echo "$pid"
      return 0
    fi
    sleep 0.1
  done
  kill "$pid" 2>/dev/null || true
  echo "lander-server did not start; see $log.err" >&2
  return 1
}

field() { sed -n "s/.*\b$1=\([^ ]*\).*/\1/p" "$2"; }

# shellcheck source=../../scripts/eval_summary.sh
source "$root/scripts/eval_summary.sh"

# One seed of one variant: train, evaluate, and write the row's fields to $dir/row.txt.
run_seed() {
  local variant=$1 seed=$2
  local dir="$out/$variant/seed-$seed"
  mkdir -p "$dir"
  local source=(--local --local-threads 1) server_pid=""
  if ((!local_mode)); then
    local started
    started=$(start_server "$dir/server") || return 1
    source=(--server "$(sed -n 1p <<<"$started")")
    server_pid=$(sed -n 2p <<<"$started")
  fi
  local flags=()
  [[ "$variant" == continuous ]] && flags=(--continuous)
  "$train_bin" train "${source[@]}" --preset "$preset" --seed "$seed" "${flags[@]}" \
    --output "$dir" --metrics off --no-plot --progress-every 10 "${extra[@]}" \
    >"$dir/train.log" 2>"$dir/train.err" || echo "seed $seed: lander-train train failed" >&2
  local policy="$dir/best.bin"
  [[ -f "$policy" ]] || policy="$dir/checkpoint.bin"
  "$train_bin" eval "${source[@]}" --checkpoint "$policy" --episodes "$eval_episodes" \
    --summary-only >"$dir/eval-sampled.log" 2>"$dir/eval.err"
  "$train_bin" eval "${source[@]}" --checkpoint "$policy" --episodes "$eval_episodes" \
    --summary-only --deterministic >"$dir/eval-deterministic.log" 2>>"$dir/eval.err"
  # Not *.log: scripts/headline_table.py reads the kept policy's logs by that name.
  "$train_bin" eval "${source[@]}" --checkpoint "$policy" --episodes "$eval_episodes" \
    --summary-only --temperature 1 >"$dir/eval-temperature-1.txt" 2>>"$dir/eval.err"
  if [[ -n "$server_pid" ]]; then
    kill "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
  fi
  local s="$dir/summary.txt" solved steps wall best
  solved=$(field solved "$s")
  if [[ "$solved" == 1 ]]; then
    steps=$(field solved_at_env_steps "$s")
    wall=$(field solved_at_wall_seconds "$s")
  else
    steps=$(field env_steps "$s")
    wall=$(field wall_seconds "$s")
  fi
  best=$(field best_validation "$s")
  read -r smean sworst slanded <<<"$(eval_summary_fields "$dir/eval-sampled.log")"
  read -r dmean _ _ <<<"$(eval_summary_fields "$dir/eval-deterministic.log")"
  read -r omean _ olanded <<<"$(eval_summary_fields "$dir/eval-temperature-1.txt")"
  echo "$seed $solved $steps $wall $(field env_steps "$s") $(field wall_seconds "$s")" \
    "${best:--} $smean $slanded $sworst $dmean $omean $olanded" >"$dir/row.txt"
}

load() { cut -d' ' -f1-3 /proc/loadavg; }
printf "machine: %s, %s cores; load average at start %s; %s\n" \
  "$(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -1)" "$(nproc)" "$(load)" \
  "$( ((local_mode)) && echo "in-process (--local)" || echo "a fresh lander-server per seed on loopback")"
for variant in $variants; do
  printf "\n%s preset, %s, kept policy over %s sampled (its eval temperature), %s deterministic" \
    "$preset" "$variant" "$eval_episodes" "$eval_episodes"
  printf " and %s sampled episodes at temperature 1%s\n" "$eval_episodes" \
    "${extra[*]:+; extra flags: ${extra[*]}}"
  printf "%-5s %-6s %10s %7s | %11s %7s | %7s | %8s %7s %7s | %8s | %8s %7s\n" seed solved \
    "solve at" "wall s" "total steps" "total s" "best" "sampled" ">=200" "worst" "determ." \
    "t=1" ">=200"
  running=0
  for seed in $seeds; do
    run_seed "$variant" "$seed" &
    if ((++running >= jobs)); then wait -n || true; running=$((running - 1)); fi
  done
  wait || true
  rows="$out/$variant/rows.txt"
  : >"$rows"
  for seed in $seeds; do
    row="$out/$variant/seed-$seed/row.txt"
    if [[ -s "$row" ]]; then cat "$row" >>"$rows"; else echo "seed $seed: no result" >&2; fi
  done
  awk -v n_eval="$eval_episodes" '
    function median(a, n,   i, j, t) {
      for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }
      return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
    }
    {
      printf "%-5s %-6s %10d %7.1f | %11d %7.1f | %7s | %8.1f %3d/%-3d %7.1f | %8.1f | %8.1f %3d/%-3d\n",
             $1, $2 == 1 ? "yes" : "no", $3, $4, $5, $6, $7 == "-" ? "-" : sprintf("%.1f", $7),
             $8, $9, n_eval, $10, $11, $12, $13, n_eval
      n++; solved += $2; steps[n] = $3; total[n] = $6; sm[n] = $8; dm[n] = $11; om[n] = $12
      if (n == 1 || $13 < omin) omin = $13
      if (n == 1 || $8 < smin) smin = $8
      if (n == 1 || $9 < lmin) lmin = $9
      if (n == 1 || $10 < worst) worst = $10
      if (n == 1 || $11 < dmin) dmin = $11
    }
    END {
      if (n == 0) exit
      printf "solved %d/%d; env steps to solve: median %d; whole-run wall-clock: median %.1f s\n",
             solved, n, median(steps, n), median(total, n)
      printf "sampled mean: median %.1f, lowest %.1f; fewest episodes >= 200: %d of %d; " \
             "worst episode %.1f; deterministic mean: median %.1f, lowest %.1f\n",
             median(sm, n), smin, lmin, n_eval, worst, median(dm, n), dmin
      printf "at temperature 1: sampled mean: median %.1f; fewest episodes >= 200: %d of %d\n",
             median(om, n), omin, n_eval
    }' "$rows"
done
printf "\nload average at the end %s; runs, logs and evaluations: %s\n" "$(load)" "$out"
