#!/usr/bin/env bash
# Installs every Debian bookworm package the project builds, tests and runs with.
# Idempotent: packages already present are left alone; apt's lists are refreshed at most
# once per run, and only when something is missing. Must run as root (or via sudo).
set -euo pipefail

# Build and test set. Runtime-only extras (docker, prometheus for promtool, python for the
# Python client package and its tests) are part of the test set because the test command
# needs them.
BUILD_PKGS=(
  cmake g++ make pkg-config ninja-build
  libgrpc++-dev libgrpc-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libbox2d-dev libeigen3-dev prometheus-cpp-dev
  libgtest-dev libgmock-dev
  libcli11-dev nlohmann-json3-dev libspdlog-dev libfmt-dev
  libcairo2-dev libgif-dev gnuplot-nox
  libssl-dev openssl
)
TEST_PKGS=(
  prometheus prometheus-pushgateway python3 python3-grpcio python3-protobuf python3-numpy curl
  python3-venv python3-pip python3-setuptools
  clang libclang-rt-14-dev  # the ASan+UBSan and TSan builds of scripts/test.sh
  docker.io docker-compose debootstrap
  python3-yaml
  chromium  # tests/monitoring: the training page loaded in a headless browser
)
# kubectl renders docker/k8s in a test (`kubectl kustomize`, offline). Debian ships it as
# kubernetes-client; a kubectl that is already installed (e.g. a cloud SDK's, which dpkg would
# refuse to overwrite) serves as well.
if ! command -v kubectl >/dev/null 2>&1; then TEST_PKGS+=(kubernetes-client); fi

want=("${BUILD_PKGS[@]}")
if [[ "${1:-}" != "--build-only" ]]; then want+=("${TEST_PKGS[@]}"); fi

missing=()
for p in "${want[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#want[@]} packages present"
  exit 0
fi

SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
