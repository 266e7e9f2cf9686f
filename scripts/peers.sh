#!/usr/bin/env bash
# tela against its peers on this machine's CPU, in one run:
#
#   bash scripts/peers.sh [OUT_DIR] [SIZES] [THREADS] [ROUNDS]
#
# Builds tela in release, installs Taichi and Warp (scripts/peers/requirements.txt)
# into a virtualenv at .venv-peers (or $TELA_PEERS_VENV; skipped when the pins are
# installed), checks each peer's 32 x 32 run against tela's f64 run, then times
# `tela bench` and both peers on paper-static at SIZES x SIZES (default
# 32,128,512) and writes OUT_DIR/peers-<host>-<time>.json (default OUT_DIR:
# bench-out), ROUNDS times over (default 3), interleaved. THREADS (default 2)
# goes to tela and Taichi; Warp's CPU device runs one thread.
set -euo pipefail

cd "$(dirname "$0")/.."
OUT_DIR="${1:-bench-out}"
SIZES="${2:-32,128,512}"
THREADS="${3:-2}"
ROUNDS="${4:-3}"
VENV="${TELA_PEERS_VENV:-.venv-peers}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-target}"

if ! command -v cargo >/dev/null; then
    echo "peers: cargo not found; install Rust (https://rustup.rs) first" >&2
    exit 1
fi
if [ ! -x "$VENV/bin/python" ]; then
    if ! python3 -c "import venv, ensurepip" >/dev/null 2>&1; then
        if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
        $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq python3-venv >/dev/null
    fi
    python3 -m venv "$VENV"
fi
pins="$(sha256sum scripts/peers/requirements.txt | cut -d' ' -f1)"
if [ "$(cat "$VENV/.peers-requirements" 2>/dev/null)" != "$pins" ]; then
    echo "peers: installing scripts/peers/requirements.txt into $VENV"
    "$VENV/bin/python" -m pip install -q --disable-pip-version-check -r scripts/peers/requirements.txt
    echo "$pins" >"$VENV/.peers-requirements"
fi

cargo build --release -p tela-cli
mkdir -p "$OUT_DIR"
OUT="$OUT_DIR/peers-$(hostname -s 2>/dev/null || echo host)-$(date +%Y%m%dT%H%M%S).json"
"$VENV/bin/python" scripts/peers/bench_peers.py --tela "$CARGO_TARGET_DIR/release/tela" --sizes "$SIZES" \
    --threads "$THREADS" --rounds "$ROUNDS" --json "$OUT"
echo "peers: results in $OUT"
