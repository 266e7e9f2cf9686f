#!/usr/bin/env bash
# GPU benchmark of tela-gpu, in one go on a fresh machine with a GPU.
#
#   scripts/gpu-bench.sh [OUT_DIR] [SIZES]
#
# Builds in release, prints the adapter, runs the paper scene resampled to
# SIZES x SIZES points (default 32,64,128,256,512,1024) on both kernel paths
# (fused only where the cloth is small enough, see FUSED_MAX_POINTS), and
# writes OUT_DIR/gpu-bench-<host>-<time>.json (default OUT_DIR: bench-out).
# Large sizes use 0.8 x the stable dt where the scene's 5e-6 s is above it.
# Extra knobs: MIN_SECONDS (timing window per case, default 3), SUBSTEPS
# (steps per frame, default the scene's 400), INTEGRATOR (rk4).
set -euo pipefail

cd "$(dirname "$0")/.."
OUT_DIR="${1:-bench-out}"
SIZES="${2:-32,64,128,256,512,1024}"
MIN_SECONDS="${MIN_SECONDS:-3}"
INTEGRATOR="${INTEGRATOR:-rk4}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-target}"

if ! command -v cargo >/dev/null; then
    echo "gpu-bench: cargo not found; install Rust (https://rustup.rs) first" >&2
    exit 1
fi
command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv || true
command -v vulkaninfo >/dev/null && vulkaninfo --summary 2>/dev/null | grep -E "deviceName|driverName|apiVersion" || true

mkdir -p "$OUT_DIR"
OUT="$OUT_DIR/gpu-bench-$(hostname -s 2>/dev/null || echo host)-$(date +%Y%m%dT%H%M%S).json"

cargo build --release -p tela-gpu --example gpu_bench
args=(--sizes "$SIZES" --paths per-stage,fused --integrator "$INTEGRATOR" --min-seconds "$MIN_SECONDS" --json "$OUT")
if [[ -n "${SUBSTEPS:-}" ]]; then
    args+=(--substeps "$SUBSTEPS")
fi
"$CARGO_TARGET_DIR/release/examples/gpu_bench" "${args[@]}"
echo "gpu-bench: results in $OUT"
