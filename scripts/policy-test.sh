#!/usr/bin/env bash
# Copyright 2026 The Lunar Lander Service Authors.
#
# The end of the main job (scripts/run.sh), on its own so a test can run it: the article's
# test of a trained policy (10 episodes with sampled actions, "Test Episode i, Total Reward:
# x", the first three recorded as a GIF), then a summary over --episodes more episodes in
# each mode, deterministic and sampled (mean, how many >= 200, the worst; eval's seed, so the
# sampled 100 begin with the 10 test episodes), then one last line
# saying plainly whether the policy reaches the quality bar: over the sampled episodes (the
# article's protocol), a mean >= 240 and at least 95 % of them >= 200.
#
#   scripts/policy-test.sh --build DIR --server ADDR --checkpoint FILE [--record FILE]
#                          [--episodes 100] [--not-solved]
#
# --not-solved: the run ended without meeting the solve rule (the checkpoint is its last
# state); the last line says so.
set -euo pipefail

build=build
server=""
checkpoint=""
record=""
episodes=100
solved=1
while (($#)); do
  case "$1" in
    --build) build=$2; shift 2 ;;
    --server) server=$2; shift 2 ;;
    --checkpoint) checkpoint=$2; shift 2 ;;
    --record) record=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --not-solved) solved=0; shift ;;
    *) echo "unknown argument $1 (see the header of $0)" >&2; exit 2 ;;
  esac
done
[[ -n "$server" && -n "$checkpoint" ]] || { echo "--server and --checkpoint are required" >&2; exit 2; }
train_bin="$build/trainer/lander-train"
bar_mean=240
bar_percent=95

echo "The article's test of $checkpoint (10 episodes, sampled actions):"
"$train_bin" eval --server "$server" --checkpoint "$checkpoint" --episodes 10 \
  ${record:+--record "$record"}

echo "Summary of $checkpoint over $episodes episodes in each mode (the sampled ones begin with the 10 above):"
summaries=()
for mode in deterministic sampled; do
  flags=(--summary-only)
  [[ "$mode" == deterministic ]] && flags+=(--deterministic)
  line=$("$train_bin" eval --server "$server" --checkpoint "$checkpoint" --episodes "$episodes" \
    "${flags[@]}")
  echo "$line"
  summaries+=("$line")
done

# The sampled mode's summary ("M a K": mean, worst episode, episodes >= 200).
source "$(dirname "$0")/eval_summary.sh"
read -r mean worst landed < <(eval_summary_fields <<<"${summaries[1]}")
[[ -n "${landed:-}" ]] || { echo "policy-test.sh: no sampled summary from lander-train eval" >&2; exit 1; }
if awk -v m="$mean" -v k="$landed" -v n="$episodes" -v bm="$bar_mean" -v bp="$bar_percent" \
  'BEGIN { exit !(m >= bm && 100 * k >= bp * n) }'; then
  echo "Quality bar met: over $episodes sampled episodes the mean is $mean (bar $bar_mean)" \
    "and $landed of $episodes scored >= 200 (bar $bar_percent %); worst episode $worst."
else
  why="the kept policy"
  ((solved)) || why="training did not meet the solve rule within its budget, and its last policy"
  echo "QUALITY BAR NOT MET: $why scored a mean of $mean over $episodes sampled episodes" \
    "(bar $bar_mean), $landed of $episodes >= 200 (bar $bar_percent %), worst $worst;" \
    "train longer (--steps, --select-steps) or try another seed."
fi
