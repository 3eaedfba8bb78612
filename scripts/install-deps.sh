#!/usr/bin/env bash
# Installs every Debian 12 package that sgalign needs to build, test, train and benchmark.
# Used by the README and by .ci/run. Safe to run again: apt skips what is present.
set -euo pipefail

packages=(
  build-essential cmake pkg-config curl git ccache
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler grpc-proto
  libeigen3-dev libceres-dev libpcl-dev libqhull-dev libhiredis-dev prometheus-cpp-dev redis-server
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev libcpp-httplib-dev libnanoflann-dev
  python3-torch python3-numpy python3-grpcio python3-protobuf python3-yaml libopenblas0-pthread
  clang-format
  # The map viewer (three.js, served by the REST front end) and its browser test.
  libjs-three chromium
  # The sanitized test suites and the fuzz targets (fuzz/run.sh): clang, its runtime with
  # libFuzzer and the sanitizers (only recommended by clang, so not pulled in by
  # --no-install-recommends), and llvm-symbolizer for readable sanitizer reports.
  clang libclang-rt-14-dev llvm
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if ((${#missing[@]})); then
  sudo_cmd=""
  [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  echo "installing: ${missing[*]}"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "all build dependencies present"
fi
