#!/usr/bin/env bash
# tela in the browser: builds the page (crates/tela-web) into target/web/:
# index.html, main.js, style.css, the wasm-bindgen glue (tela_web.js), the
# .wasm and the scene presets (scenes/*.toml; the .wasm embeds them too).
#
#   scripts/web.sh            build
#   scripts/web.sh serve [P]  build, then serve target/web/ on 127.0.0.1:P (default 8080)
#   scripts/web.sh test       build, then the headless Chromium test (crates/tela-web/tests/page.test.js)
#
# Set-up (the wasm target, wasm-bindgen-cli at Cargo.lock's version, Chromium,
# playwright-core) is in scripts/setup.sh; each step is skipped when done.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh
tela_setup_web

target_dir=${CARGO_TARGET_DIR:-target}
cargo build --release --target wasm32-unknown-unknown -p tela-web
rm -rf target/web
mkdir -p target/web/scenes
wasm-bindgen --target web --no-typescript --out-dir target/web "$target_dir/wasm32-unknown-unknown/release/tela_web.wasm"
cp crates/tela-web/www/* target/web/
cp scenes/*.toml target/web/scenes/
echo "web: built target/web/ ($(du -k target/web/tela_web_bg.wasm | cut -f1) KiB of wasm)"

case "${1:-build}" in
  build) ;;
  serve) exec node crates/tela-web/tests/serve.js target/web "${2:-8080}" ;;
  test)
    # The native GPU run the page is compared with.
    cargo build --release -p tela-cli
    TELA_BIN="$target_dir/release/tela" node crates/tela-web/tests/page.test.js
    ;;
  *)
    echo "web.sh: unknown command \`$1\`: use build, serve [PORT] or test" >&2
    exit 2
    ;;
esac
