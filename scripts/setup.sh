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

# The web page (crates/tela-web): the wasm target, wasm-bindgen-cli at Cargo.lock's version and
# playwright-core, each skipped when already there. Run by scripts/web.sh and scripts/test.sh.
tela_setup_web() {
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
}
# Python (crates/tela-py): a virtualenv at .venv (or $TELA_VENV) with the pinned
# crates/tela-py/requirements-dev.txt, and the tela module built into it with
# maturin. The packages are installed only when the pins changed (a stamp in
# the venv); the module is rebuilt incrementally (cargo's target/).
# Run by scripts/test.sh, and by `bash scripts/setup.sh` itself; the other scripts that
# source this file need no Python.
tela_setup_python() {
  tela_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
  TELA_VENV="${TELA_VENV:-$tela_root/.venv}"
  if [ ! -x "$TELA_VENV/bin/python" ]; then
    if ! python3 -c "import venv, ensurepip" >/dev/null 2>&1; then
      if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
      $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq python3-venv >/dev/null
    fi
    echo "setup: creating $TELA_VENV"
    python3 -m venv "$TELA_VENV"
  fi
  tela_pins="$(sha256sum "$tela_root/crates/tela-py/requirements-dev.txt" | cut -d' ' -f1)"
  if [ "$(cat "$TELA_VENV/.tela-requirements" 2>/dev/null)" != "$tela_pins" ]; then
    echo "setup: installing crates/tela-py/requirements-dev.txt into $TELA_VENV"
    "$TELA_VENV/bin/python" -m pip install -q --disable-pip-version-check -r "$tela_root/crates/tela-py/requirements-dev.txt"
    echo "$tela_pins" >"$TELA_VENV/.tela-requirements"
  fi
  # pyo3's build script then sees the same interpreter for cargo's builds and maturin's.
  export PYO3_PYTHON="$TELA_VENV/bin/python"
  # maturin's build backend runs the venv's `maturin`: the venv's bin first on PATH.
  PATH="$TELA_VENV/bin:$PATH" "$TELA_VENV/bin/python" -m pip install -q --disable-pip-version-check --no-build-isolation \
    --no-deps "$tela_root/crates/tela-py"
  tela_setup_export_tools
}
# Export checks (crates/tela-cli/tests/export.rs): Pixar's USD (usd-core) and
# pygltflib in the same virtualenv, pinned in crates/tela-export/tests/tools/requirements.txt
# and installed when the pins change; the Khronos glTF validator (npm) in that folder's node_modules.
tela_setup_export_tools() {
  local tools="$tela_root/crates/tela-export/tests/tools" pins
  pins="$(sha256sum "$tools/requirements.txt" | cut -d' ' -f1)"
  if [ "$(cat "$TELA_VENV/.tela-export-requirements" 2>/dev/null)" != "$pins" ]; then
    echo "setup: installing crates/tela-export/tests/tools/requirements.txt into $TELA_VENV"
    "$TELA_VENV/bin/python" -m pip install -q --disable-pip-version-check -r "$tools/requirements.txt"
    echo "$pins" >"$TELA_VENV/.tela-export-requirements"
  fi
  if [ ! -f "$tools/node_modules/gltf-validator/package.json" ]; then
    if ! command -v npm >/dev/null 2>&1; then
      if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
      $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq nodejs npm >/dev/null
    fi
    echo "setup: installing the glTF validator into $tools/node_modules"
    (cd "$tools" && npm ci --no-audit --no-fund --silent)
  fi
}
if [ "${BASH_SOURCE[0]}" = "$0" ]; then
  tela_setup_web
  tela_setup_python
fi
