#!/usr/bin/env bash
# Long runs: paper-moving for 1e7 steps on the CPU and 1e6 on the GPU backend
# (lavapipe where there is no GPU), with both responses, each checked for a
# finite state, bounded energy, point depth 0 under ray-sphere and flat memory
# (crates/tela-cli/tests/soak.rs says what each check is and why). About 45
# minutes on a 2-core machine. The figures go to DIR/soak.json (default target/soak).
# CI runs the same test at 1e5 CPU and 1e4 GPU steps as part of `cargo test`.
#   scripts/soak.sh [DIR]    (TELA_SOAK_CPU_STEPS, TELA_SOAK_GPU_STEPS override the step counts)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh

out=${1:-target/soak}
mkdir -p "$out"
out=$(cd "$out" && pwd)
export TELA_SOAK_CPU_STEPS=${TELA_SOAK_CPU_STEPS:-1e7}
export TELA_SOAK_GPU_STEPS=${TELA_SOAK_GPU_STEPS:-1e6}
export TELA_SOAK_DIR=$out
# One run at a time: each has the machine to itself, as its timings and memory figures assume.
cargo test --release -p tela-cli --test soak -- --nocapture --test-threads 1
# Both arrays as one (each file is a pretty-printed JSON array: "[", its items, "]").
{ echo "["; sed '1d;$d' "$out/soak-cpu.json"; echo ","; sed '1d;$d' "$out/soak-gpu.json"; echo "]"; } >"$out/soak.json"
echo "soak: wrote $out/soak.json"
