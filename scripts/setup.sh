#!/usr/bin/env bash
# Installs what tela's build and tests need on a fresh Debian/Ubuntu machine:
# a Rust toolchain (if missing) and lavapipe (Mesa's CPU Vulkan driver) so the
# GPU tests run their real shaders without a GPU, plus Xvfb for the viewer test.
set -euo pipefail

need=()
for pkg in mesa-vulkan-drivers xvfb xauth libvulkan1 libx11-6 libxkbcommon-x11-0; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
  echo "setup: installing ${need[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi

if ! command -v cargo >/dev/null 2>&1; then
  if [ -x "$HOME/.cargo/bin/cargo" ]; then
    export PATH="$HOME/.cargo/bin:$PATH"
  else
    echo "setup: no cargo found; install Rust from https://rustup.rs (rustup, stable toolchain)" >&2
    exit 1
  fi
fi
