#!/usr/bin/env bash
# The README's test command. On a fresh Debian bookworm machine (as root, or with sudo) it
# installs every package the suites need and runs three builds, each in its own folder:
#   build       Release, every suite: unit, slow (statistics), integration (real lander-server
#               processes on loopback) and docker (images built from this tree, the compose
#               stack with Prometheus). Extra arguments go to this ctest, e.g. `-L unit`.
#   headline    scripts/headline.sh --short on the Release build: the README's headline
#               figures re-measured here (a few minutes), printed, not asserted; it fails only
#               if a benchmark gave no figure or crashed.
#   build-asan  clang, AddressSanitizer + UndefinedBehaviorSanitizer (+ LeakSanitizer): the unit
#               and integration suites, and the fuzz smoke when the tree has fuzz targets.
#   build-tsan  clang, ThreadSanitizer: the threaded in-process suites (worker pool, vector
#               envs, registry, trainer recovery).
# Any sanitizer report, from a test binary or from a server/client/trainer process a test
# started, fails the run: every report is fatal and is also written to a log folder that is
# checked after each suite. LANDER_TEST_STAGES selects stages (default "release headline asan
# tsan").
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

bash scripts/install-deps.sh

STAGES=${LANDER_TEST_STAGES:-release headline asan tsan}
BUILD_DIR=${BUILD_DIR:-build}
JOBS=$(nproc)
# ccache only when this machine has it (a clean CI machine may not; it must not be required).
LAUNCHER=()
if command -v ccache >/dev/null; then LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
SECONDS=0
stage_times=()

# The one trainer test that trains to a solve (minutes in Release) stays out of the
# sanitizer builds: every code path it takes is also taken by CliTrainsEvaluatesAndResumes.
SLOW_UNDER_SANITIZERS='CliSolvesWithTheDefaults'

release_stage() {
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DLANDER_BUILD_TESTS=ON \
    "${LAUNCHER[@]}"
  cmake --build "$BUILD_DIR" -j"$JOBS"
  ctest --test-dir "$BUILD_DIR" --output-on-failure --timeout 1800 "$@"
}

# The headline figures of the README on this machine, from the Release build (which must
# have run first, in this invocation or an earlier one).
headline_stage() {
  bash scripts/headline.sh --short --build "$BUILD_DIR"
}

# configure_sanitized DIR OPTION...: a clang build with -O1 and line tables only (enough for
# symbolised stacks at a fraction of full debug info's compile time), no benchmarks.
configure_sanitized() {
  local dir=$1
  shift
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG" \
    -DLANDER_BUILD_TESTS=ON -DLANDER_BUILD_BENCHMARKS=OFF "${LAUNCHER[@]}" "$@"
}

# check_reports DIR: fails (printing them) if any sanitizer wrote a report into DIR.
check_reports() {
  local dir=$1
  if compgen -G "$dir/*" >/dev/null; then
    echo "test.sh: sanitizer reports in $dir:" >&2
    for f in "$dir"/*; do
      echo "==== $f" >&2
      cat "$f" >&2
    done
    return 1
  fi
}

asan_stage() {
  local dir=$BUILD_DIR-asan
  configure_sanitized "$dir" -DLANDER_ENABLE_SANITIZERS=ON -DLANDER_BUILD_FUZZERS=ON
  cmake --build "$dir" -j"$JOBS"
  local reports=$ROOT/$dir/sanitizer-reports
  rm -rf "$reports" && mkdir -p "$reports"
  # Inherited by every process the tests start (tests/support/server_process.cc execs the
  # server with the test's environment), so a report in a server fails the run too.
  export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:strict_string_checks=1:check_initialization_order=1:detect_stack_use_after_return=1:log_path=$reports/asan"
  export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:log_path=$reports/ubsan"
  # print_suppressions=0: the list of suppressions used is not a report (it would land in
  # the reports folder and fail the stage).
  export LSAN_OPTIONS="suppressions=$ROOT/tests/sanitizers/lsan.supp:print_suppressions=0"
  # The reports are printed even when a test failed (a crashed server often fails one).
  local rc=0
  ctest --test-dir "$dir" --output-on-failure --timeout 1800 -L 'unit|integration' \
    -E "$SLOW_UNDER_SANITIZERS" || rc=$?
  check_reports "$reports" || rc=1
  ((rc == 0)) || return "$rc"
  # The fuzz smoke (tests/fuzz, LANDER_BUILD_FUZZERS) shares this build; a tree without fuzz
  # targets has no tests with that label, which is not an error.
  if ctest --test-dir "$dir" -N -L fuzz | grep -q 'Total Tests: [1-9]'; then
    ctest --test-dir "$dir" --output-on-failure -L fuzz || rc=$?
    check_reports "$reports" || rc=1
    ((rc == 0)) || return "$rc"
  else
    echo "test.sh: no fuzz targets in this tree; fuzz smoke skipped"
  fi
  unset ASAN_OPTIONS UBSAN_OPTIONS LSAN_OPTIONS
}

# The threaded suites that run in one process: the worker pool, vector envs on it, the
# registry (reaper thread), the sessions' request path (RequestRunner from many threads, with
# session ends and the reaper racing the requests) and the trainer's recovery from env
# failures. The suites that go through gRPC (sessions over the wire, server lifecycle, trainer
# e2e) are not run under TSan: Debian's gRPC
# and Abseil are not built with it, so their locks are invisible to it and every handoff
# between gRPC's threads is reported as a race (411 reports in a 10 s session load of a TSan
# lander-server; see docs/robustness.md). Hiding those would take suppressions that match
# every stack through gRPC, our own code included.
TSAN_TARGETS=(sim_tests server_unit_tests trainer_unit_test)
TSAN_TESTS='WorkerPoolTest\.|VectorEnvTest\.|EnvRegistryTest\.|RequestRunnerConcurrencyTest\.|TrainTest\.Recovers'

tsan_stage() {
  local dir=$BUILD_DIR-tsan
  configure_sanitized "$dir" -DLANDER_ENABLE_TSAN=ON
  cmake --build "$dir" -j"$JOBS" --target "${TSAN_TARGETS[@]}"
  local reports=$ROOT/$dir/sanitizer-reports
  rm -rf "$reports" && mkdir -p "$reports"
  export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$ROOT/tests/sanitizers/tsan.supp:log_path=$reports/tsan"
  local rc=0
  ctest --test-dir "$dir" --output-on-failure --timeout 1800 -R "$TSAN_TESTS" || rc=$?
  check_reports "$reports" || rc=1
  ((rc == 0)) || return "$rc"
  unset TSAN_OPTIONS
}

for stage in $STAGES; do
  start=$SECONDS
  case $stage in
    release) release_stage "$@" ;;
    headline) headline_stage ;;
    asan) asan_stage ;;
    tsan) tsan_stage ;;
    *) echo "test.sh: unknown stage '$stage' (release, headline, asan, tsan)" >&2; exit 2 ;;
  esac
  stage_times+=("$stage $((SECONDS - start)) s")
done
echo "test.sh: all stages passed (${stage_times[*]}; total $SECONDS s)"
