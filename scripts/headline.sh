#!/usr/bin/env bash
# Copyright 2026 The Lunar Lander Service Authors.
#
# The README's headline figures, re-measured on the machine at hand in one run: every
# benchmark behind the table's rows (simulator speed, round trips and remote/in-process
# against the RPC floor, fair sharing against the floor beside the neighbour, the Python
# client against the C++ one, training to a solve and the evaluation of best.bin, the PPO
# learner, load and memory, fuzzing where a fuzz build exists), then the table with the
# machine (CPU model, cores), the commit and the load average.
#
#   scripts/headline.sh [--short] [--markdown FILE] [--build DIR] [--fuzz-build DIR]
#                       [--work DIR] [--seeds "1 2 3 4 5"]
#
#   --short        a few minutes in all: shorter cells, one training seed (fewer eval
#                  episodes), no continuous training, 3 s load cases. Default: the full
#                  run (about 15 minutes on 2 shared cores; --short about 3).
#   --markdown F   also write the table as Markdown: between `<!-- headline:begin -->` and
#                  `<!-- headline:end -->` when F has those lines (README.md does), else as F.
#   --build DIR    the Release build (default: build); it needs the benchmarks and the
#                  Python package (cmake's defaults).
#   --fuzz-build D a fuzz build (LANDER_BUILD_FUZZERS, e.g. build-fuzz or build-asan) whose
#                  targets scripts/fuzz.sh runs; default build-fuzz when it has them, else
#                  the fuzz row is left out.
#   --work DIR     keep every benchmark's raw output here (default: a temporary folder).
#   --seeds S      training seeds (default "1 2 3 4 5", --short "1").
#
# Figures are printed, never compared with targets. Exits 1 if a benchmark produced no
# figure (a program crashed or failed), 0 otherwise, even where a benchmark's own target was
# missed.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
short=0
markdown=""
build="$root/build"
fuzz_build=""
work=""
seeds=""
while (($#)); do
  case "$1" in
    --short) short=1; shift ;;
    --markdown) markdown=$(realpath -m "$2"); shift 2 ;;
    --build) build=$(realpath -m "$2"); shift 2 ;;
    --fuzz-build) fuzz_build=$(realpath -m "$2"); shift 2 ;;
    --work) work=$(realpath -m "$2"); shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    -h|--help) sed -n '3,29p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "headline.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
python=/usr/bin/python3
[[ -x $python ]] || python=python3
for bin in server/lander-server client/lander-client trainer/lander-train server/sim/lander-sim \
    trainer/bench/learner_bench; do
  [[ -x $build/$bin ]] ||
    { echo "headline.sh: $build/$bin not built (cmake --build $build)" >&2; exit 2; }
done
[[ -d $build/python/lib/lander_client ]] ||
  { echo "headline.sh: $build/python/lib has no lander_client (cmake --build $build)" >&2; exit 2; }
if [[ -z $fuzz_build ]] && compgen -G "$root/build-fuzz/tests/fuzz/fuzz_*" >/dev/null; then
  fuzz_build=$root/build-fuzz
fi

if [[ -z $work ]]; then
  work=$(mktemp -d /tmp/lander-headline-XXXXXX)
  # Kept when a figure is missing: the table names the logs in it.
  trap 'rc=$?; ((rc == 0)) && rm -rf "$work" || echo "headline.sh: raw outputs kept in $work" >&2' EXIT
fi
mkdir -p "$work"
: >"$work/steps.tsv"

# The figures of each mode: --short keeps each benchmark to seconds, training to one seed.
if ((short)); then
  sim_seconds=0.5 bench=(--seconds 0.3 --rounds 2 --batches 1,64 --sessions 1,4)
  fair=(--seconds 2 --rounds 4) py=(--seconds 1 --rounds 2 --transports unary)
  seeds=${seeds:-1} eval_episodes=20 continuous=0 learner_updates=20 load_seconds=3
  fuzz_seconds=5
else
  sim_seconds=2 bench=() fair=(--seconds 4 --rounds 8) py=(--seconds 3 --rounds 6)
  seeds=${seeds:-1 2 3 4 5} eval_episodes=100 continuous=1 learner_updates=60 load_seconds=20
  fuzz_seconds=30
fi

loadavg() { cut -d' ' -f1-3 /proc/loadavg; }
dirty=$(git -C "$root" status --porcelain --untracked-files=no 2>/dev/null | grep -q . &&
  echo +dirty || true)
{
  echo "cpu=$(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -1)"
  echo "cores=$(nproc)"
  echo "commit=$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)$dirty"
  echo "date=$(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "mode=$( ((short)) && echo short || echo full)"
  echo "load_before=$(loadavg)"
} >"$work/meta.txt"

# step NAME COMMAND...: runs a benchmark with its stdout in WORK/NAME.out and its stderr in
# WORK/NAME.err, and records its exit code and time. A failing benchmark does not stop the
# others; the table says which figures it could not give.
step() {
  local name=$1 start=$SECONDS rc=0
  shift
  local command="$*"
  command=${command//[$'\t\n']/ }
  echo "headline.sh: $name: $command" >&2
  (cd "$root" && "$@") >"$work/$name.out" 2>"$work/$name.err" || rc=$?
  ((rc == 0)) || echo "headline.sh: $name exited $rc (log: $work/$name.err)" >&2
  printf '%s\t%s\t%s\t%s\n' "$name" "$rc" "$((SECONDS - start))" "$command" >>"$work/steps.tsv"
}

sim=$build/server/sim/lander-sim
client=$build/client/lander-client
step replay "$sim" replay --reference tests/data/lunar_lander_v3_episodes.jsonl --json
heuristic="'$sim' heuristic --json >'$work/heuristic_discrete.out'"
heuristic+=" && '$sim' heuristic --continuous --json >'$work/heuristic_continuous.out'"
step heuristic bash -c "$heuristic"
step sim "$sim" bench --seconds "$sim_seconds" --json
step bench client/bench/run_bench.sh --build-dir "$build" --workers 2 -- "${bench[@]}" \
  --json "$work/bench.json"
step fairness client/bench/run_bench.sh --build-dir "$build" --workers 2 --fairness -- \
  "${fair[@]}" --json "$work/fairness.json"
step python env PYTHONPATH="$build/python/lib" LANDER_SERVER_BINARY="$build/server/lander-server" \
  LANDER_CLIENT_BINARY="$client" LANDER_SIM_BINARY="$sim" \
  "$python" -m lander_client.bench "${py[@]}" --batches 64 --streams 1 --json "$work/python.json"
# solve.sh as of issue 20 runs both variants unless told --variants; the earlier one has no
# such flag and runs the discrete lander by default.
discrete=()
grep -q -- '--variants)' "$root/trainer/bench/solve.sh" 2>/dev/null &&
  discrete=(--variants discrete)
step train_fast trainer/bench/solve.sh --build "$build" "${discrete[@]}" --seeds "$seeds" \
  --eval-episodes "$eval_episodes" --out "$work/train_fast"
if ((continuous)); then
  step train_continuous trainer/bench/solve.sh --build "$build" --continuous --seeds "$seeds" \
    --eval-episodes "$eval_episodes" --out "$work/train_continuous"
fi
step learner "$build/trainer/bench/learner_bench" --updates "$learner_updates"
if [[ -n $fuzz_build ]]; then
  step fuzz scripts/fuzz.sh --no-build --build "$fuzz_build" --work "$work/fuzz-work" \
    --seconds "$fuzz_seconds"
fi
step load client/bench/load.sh --build-dir "$build" --seconds "$load_seconds" \
  --json "$work/load.json"
echo "load_after=$(loadavg)" >>"$work/meta.txt"

echo
"$python" "$root/scripts/headline_table.py" "$work" ${markdown:+--markdown "$markdown"}
