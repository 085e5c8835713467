#!/usr/bin/env bash
# Sourced by scripts/policy-test.sh and trainer/bench/solve.sh: the one parser of the summary
# line `lander-train eval` prints last.

# eval_summary_fields [FILE]: from eval's summary line ("Mean reward over N <mode> episodes
# [(temperature t)]: M +- S (min a, max b, K of N >= 200)"), the last in FILE (or stdin),
# prints "M a K".
eval_summary_fields() {
  sed -n 's/^Mean reward over [0-9]* [a-z]* episodes\( (temperature [0-9.e+-]*)\)\{0,1\}: \([-0-9.]*\) +- [0-9.]* (min \([-0-9.]*\), max [-0-9.]*, \([0-9]*\) of [0-9]* >= 200)$/\2 \3 \4/p' "$@" | tail -1
}
