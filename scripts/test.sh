#!/usr/bin/env bash
# The test suite: formatting, lints, then every test in release mode (the
# physics tests simulate hundreds of thousands of steps; GPU tests run on
# whatever Vulkan device exists, lavapipe here).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh
tela_setup_web
tela_setup_python

cargo fmt --all --check
cargo clippy --workspace --all-targets --release -- -D warnings
# Every public item documented (#![warn(missing_docs)] in each library), no broken doc links.
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --lib
cargo test --workspace --release
# The Python module against the CLI it binds, and its sweeps on a local Ray
# cluster (crates/tela-py/tests; setup.sh built the module into its venv).
"$TELA_VENV/bin/python" -m pytest -q crates/tela-py/tests
# The web page: built to wasm, run in headless Chromium on SwiftShader, compared with the native GPU solver.
bash scripts/web.sh test
