#!/usr/bin/env bash
# Installs the Debian 12 packages toonstyle needs (only those missing), then
# configures and builds the release preset. Used by both README commands and
# by .ci/run. Set TOONSTYLE_PRESET=debug for the sanitizer build, and
# TOONSTYLE_TARGETS="a b ..." to build only those targets (the demo does:
# a first run then compiles no test binaries).
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libeigen3-dev libopencv-dev libspdlog-dev nlohmann-json3-dev
  libyaml-cpp-dev libsqlite3-dev libssl-dev
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev
  libgtest-dev libgmock-dev
  python3 python3-numpy ffmpeg
  python3-grpcio python3-protobuf python3-pytest openssl
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""
  if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
else
  echo "setup: all ${#PACKAGES[@]} Debian packages present" >&2
fi

PRESET="${TOONSTYLE_PRESET:-release}"
JOBS="${TOONSTYLE_JOBS:-$(nproc)}"
cmake --preset "$PRESET" >/dev/null
if [[ -n "${TOONSTYLE_TARGETS:-}" ]]; then
  # shellcheck disable=SC2086  # a list of target names
  cmake --build --preset "$PRESET" -j "$JOBS" --target ${TOONSTYLE_TARGETS}
else
  cmake --build --preset "$PRESET" -j "$JOBS"
fi
