#!/usr/bin/env bash
# Install the Debian packages that some wheels need at import time (Open3D: libusb-1.0-0,
# libgl1; OpenMP runtime: libgomp1), only if they are missing. Safe to run repeatedly.
set -euo pipefail
need=()
have_lib() { ldconfig -p 2>/dev/null | grep -q "$1"; }
have_lib 'libusb-1.0.so.0' || need+=(libusb-1.0-0)
have_lib 'libGL.so.1' || need+=(libgl1)
have_lib 'libgomp.so.1' || need+=(libgomp1)
have_lib 'libX11.so.6' || need+=(libx11-6)
[ ${#need[@]} -eq 0 ] && exit 0
echo "installing Debian packages: ${need[*]}"
if [ "$(id -u)" -eq 0 ]; then SUDO=""; elif command -v sudo >/dev/null; then SUDO="sudo"; else
  echo "error: need root to install ${need[*]}: run 'apt-get install -y ${need[*]}' as root" >&2; exit 1; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
