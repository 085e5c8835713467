#!/usr/bin/env bash
# The README's test command. On a fresh Debian bookworm machine (as root, or with sudo) it
# installs every package the suites need, builds the project, and runs all suites with ctest:
# unit, slow (statistics), integration (real lander-server processes on loopback) and docker
# (images built from this tree, the compose stack with Prometheus). Extra arguments go to
# ctest, e.g. `scripts/test.sh -L unit`.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh

BUILD_DIR=${BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DLANDER_BUILD_TESTS=ON
cmake --build "$BUILD_DIR" -j"$(nproc)"
ctest --test-dir "$BUILD_DIR" --output-on-failure --timeout 1800 "$@"
