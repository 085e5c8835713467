#!/usr/bin/env bash
# Runs the libFuzzer targets of tests/fuzz, each for a given time (or number of runs), and
# prints per target the executions, executions per second and any crash with the path of its
# reproducer. Exits 1 if any target crashed (or failed to run), 0 otherwise.
#
#   scripts/fuzz.sh [--seconds N] [--runs N] [--build DIR] [--work DIR] [--no-build] [target ...]
#
#   --seconds N  time per target (default: $LANDER_FUZZ_SECONDS, else 30)
#   --runs N     stop a target after N executions instead (the time bound still applies)
#   --build DIR  fuzz build folder (default: build-fuzz). If it has no CMakeCache.txt it is
#                configured with:
#                  CC=clang CXX=clang++ cmake -S . -B DIR -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
#                    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
#                    -DLANDER_BUILD_FUZZERS=ON -DLANDER_BUILD_TESTS=OFF -DLANDER_BUILD_BENCHMARKS=OFF
#   --work DIR   where the grown corpora, logs and crash reproducers go (default: DIR/fuzz-work)
#   --no-build   do not (re)build the fuzz targets (ctest uses this)
#   target       request_runner, vector_env, checkpoint, replay, ... (default: every folder of
#                tests/fuzz/corpus)
#
# Each run starts from the seed corpus tests/fuzz/corpus/<target>/ (read-only: new inputs go
# to the work folder), so the seeds — regression inputs of fixed crashes among them — are
# executed first on every run.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
seconds=${LANDER_FUZZ_SECONDS:-30}
runs=""
build="$root/build-fuzz"
work=""
do_build=1
targets=()

while (($#)); do
  case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    --no-build) do_build=0; shift ;;
    -h|--help) sed -n '2,23p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || ((seconds < 1)); then
  echo "fuzz.sh: --seconds (or LANDER_FUZZ_SECONDS) must be a whole number >= 1, not '$seconds'" >&2
  exit 2
fi
if [[ -n "$runs" ]] && ! [[ "$runs" =~ ^[0-9]+$ ]]; then
  echo "fuzz.sh: --runs must be a whole number, not '$runs'" >&2
  exit 2
fi
explicit=1
if ((${#targets[@]} == 0)); then
  explicit=0  # every target this build has (token_file exists only with the token parser)
  for dir in "$root"/tests/fuzz/corpus/*/; do targets+=("$(basename "$dir")"); done
fi
work=${work:-$build/fuzz-work}

if ((do_build)); then
  if [[ ! -f "$build/CMakeCache.txt" ]]; then
    CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
      -DLANDER_BUILD_FUZZERS=ON -DLANDER_BUILD_TESTS=OFF -DLANDER_BUILD_BENCHMARKS=OFF
  fi
  if ((explicit)); then
    cmake --build "$build" -j2 --target "${targets[@]/#/fuzz_}"
  else
    mapfile -t all < <(cmake --build "$build" --target help | sed -n 's/^\(fuzz_[a-z_]*\):.*/\1/p')
    cmake --build "$build" -j2 --target "${all[@]}"
  fi
fi

# Sanitizer reports abort, so libFuzzer sees them as crashes and keeps the input.
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}

failed=0
printf '%-16s %12s %10s %8s  %s\n' target execs exec/s seconds result
for t in "${targets[@]}"; do
  bin="$build/tests/fuzz/fuzz_$t"
  seeds="$root/tests/fuzz/corpus/$t"
  if [[ ! -x "$bin" && $explicit == 0 ]]; then
    printf '%-16s %12s %10s %8s  %s\n' "$t" - - - "not built (skipped)"
    continue
  fi
  if [[ ! -x "$bin" || ! -d "$seeds" ]]; then
    printf '%-16s %12s %10s %8s  %s\n' "$t" - - - "MISSING ($bin or $seeds)"
    failed=1
    continue
  fi
  dir="$work/$t"
  rm -rf "$dir/corpus"
  mkdir -p "$dir/corpus"
  log="$dir/fuzz.log"
  args=(-max_total_time="$seconds" -timeout=30 -rss_limit_mb=2560 -print_final_stats=1
        -artifact_prefix="$dir/")
  [[ -n "$runs" ]] && args+=(-runs="$runs")
  start=$(date +%s)
  rc=0
  "$bin" "${args[@]}" "$dir/corpus" "$seeds" >"$log" 2>&1 || rc=$?
  elapsed=$(($(date +%s) - start))
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  if ((rc == 0)); then
    result="ok"
  else
    failed=1
    repro=$(sed -n 's/.*Test unit written to \(.*\)$/\1/p' "$log" | tail -1)
    reason=$(grep -m1 -E 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|invariant failed' "$log" || true)
    result="CRASH (exit $rc): ${reason:-see $log}; reproducer: ${repro:-none}; log: $log"
  fi
  printf '%-16s %12s %10s %8s  %s\n' "$t" "${execs:--}" "${rate:--}" "$elapsed" "$result"
done
exit "$failed"
