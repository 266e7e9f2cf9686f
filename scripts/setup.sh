#!/usr/bin/env bash
# Installs what tela's build and tests need on a fresh Debian/Ubuntu machine:
# a Rust toolchain (if missing) and lavapipe (Mesa's CPU Vulkan driver) so the
# GPU tests run their real shaders without a GPU, plus Xvfb for the viewer test;
# for the web page: the wasm target, wasm-bindgen-cli, Chromium and playwright-core.
set -euo pipefail

need=()
for pkg in mesa-vulkan-drivers xvfb xauth libvulkan1 libx11-6 libxkbcommon-x11-0 chromium; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
# Node may come from elsewhere than Debian's packages (its npm with it).
command -v npm >/dev/null 2>&1 || need+=(nodejs npm)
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

# The web page (scripts/web.sh): each step skipped when already done.
rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
wasm_bindgen=$(grep -A1 '^name = "wasm-bindgen"$' "$(dirname "${BASH_SOURCE[0]}")/../Cargo.lock" | sed -n 's/^version = "\(.*\)"/\1/p')
if [ "$(wasm-bindgen --version 2>/dev/null)" != "wasm-bindgen $wasm_bindgen" ]; then
  echo "setup: installing wasm-bindgen-cli $wasm_bindgen (the wasm-bindgen of Cargo.lock)"
  # --locked where the registry has every pinned dependency; otherwise the newest compatible ones.
  cargo install wasm-bindgen-cli --version "$wasm_bindgen" --locked 2>/dev/null ||
    cargo install wasm-bindgen-cli --version "$wasm_bindgen"
fi
web_tests="$(dirname "${BASH_SOURCE[0]}")/../crates/tela-web/tests"
if [ ! -d "$web_tests/node_modules/playwright-core" ]; then
  (cd "$web_tests" && npm ci --no-audit --no-fund --silent)
fi
