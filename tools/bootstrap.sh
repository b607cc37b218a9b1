#!/usr/bin/env bash
# Installs the Debian 12 packages the project builds and tests with.
# Quick when everything is present: one dpkg query, no network.
# `bootstrap.sh slurm` adds Slurm and munge for the one-node cluster test (make test-slurm).
set -euo pipefail

PACKAGES=(
  g++ cmake make ninja-build pkg-config
  libeigen3-dev libsimbody-dev libopencv-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev libmsgpack-cxx-dev
  can-utils python3-can python3-msgpack
  clang libclang-rt-14-dev
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib
  qemu-system-arm binutils-arm-none-eabi
  iproute2 util-linux
)
if [ "${1:-}" = slurm ]; then PACKAGES+=(slurm-wlm munge); fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "bootstrap: installing ${#missing[@]} Debian package(s): ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
# The daemons of slurm-wlm and munge must not start as system services (the tests start their
# own, configured in a temporary folder; slurmd's postinst fails without /etc/slurm/slurm.conf):
# where the machine has no policy-rc.d, one that refuses every start is in place for the install.
if [ "${1:-}" = slurm ] && [ ! -e /usr/sbin/policy-rc.d ]; then
  printf '#!/bin/sh\nexit 101\n' | $SUDO tee /usr/sbin/policy-rc.d >/dev/null
  $SUDO chmod +x /usr/sbin/policy-rc.d
  trap '$SUDO rm -f /usr/sbin/policy-rc.d' EXIT
fi
$SUDO apt-get update -qq </dev/null
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" </dev/null >/dev/null
echo "bootstrap: done" >&2
