#!/usr/bin/env bash
# Installs every Debian package mqrbf needs to build, test and run its demo.
# Idempotent: installs only what is missing, and touches apt only then.
set -euo pipefail

packages=(
  build-essential cmake pkg-config        # toolchain
  libeigen3-dev                           # linear algebra
  libyaml-cpp-dev                         # task files
  libcli11-dev                            # command line
  nlohmann-json3-dev                      # JSON output
  libgtest-dev libgmock-dev               # tests
  libbenchmark-dev                        # benchmarks
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib  # Cortex-M4F cross build
  qemu-system-arm                         # runs the Cortex-M4F image (tests/target)
  libnlopt-cxx-dev                        # SLSQP
  libpagmo-dev                            # NSGA-II
  qemu-system-x86 busybox-static cpio     # the vcan test VM (scripts/run-in-vcan-vm.sh)
  can-utils iproute2                      # candump, ip and tc in the vcan tests
  python3                                 # the control loop's vcan checker (tests/control/vcan)
  clang libclang-rt-14-dev                # libFuzzer for the blob parser's fuzz test (tests/fuzz)
  gnuplot-nox fonts-dejavu-core           # mqrbf plot and pareto --plot (pngcairo, svg)
  rt-tests                                # cyclictest, the reference beside bench/control_tick_bench
  ccache                                  # the second build (sanitizers) of the same sources
)

missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "setup: installing ${missing[*]}" >&2
sudo=()
if [ "$(id -u)" -ne 0 ]; then
  sudo=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -q >&2
"${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}" >&2
