#!/usr/bin/env bash
# Installs every Debian package that velest's build, tests and tools need.
# Idempotent: packages already present are not touched, and nothing is
# downloaded when everything is installed. Runs apt-get through sudo when not root.
set -euo pipefail

packages=(
  # build
  cmake g++ make ninja-build pkg-config
  libeigen3-dev libtomlplusplus-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  # ARM cross builds, run under qemu-user
  g++-aarch64-linux-gnu g++-arm-linux-gnueabihf qemu-user-static
  # format, lint, fuzzing (clang's libFuzzer runtime)
  clang clang-format clang-tidy libclang-rt-14-dev
  # real SocketCAN tests in user-mode-linux, candump/canplayer
  user-mode-linux kmod can-utils iproute2
  # benchmarks and instruction counts
  valgrind rt-tests
  # tools: code generation, evaluation plots, training
  python3 python3-numpy python3-matplotlib python3-torch libopenblas0-pthread
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup-debian: all ${#packages[@]} packages present"
  exit 0
fi

sudo=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup-debian: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo=(sudo)
fi
echo "setup-debian: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -q
"${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
