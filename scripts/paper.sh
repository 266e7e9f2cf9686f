#!/usr/bin/env bash
# The main job: the paper's experiments end to end (static and moving sphere,
# both responses, frame rates, CPU vs GPU, a time-step sweep, the radius
# offset), judged by numbers: writes OUT/report.md, summary.json, CSVs, PNGs.
# About 15 minutes on a 2-core machine. Usage: scripts/paper.sh [OUT] [extra tela paper flags]
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh
out=${1:-out/paper}
shift || true

cargo build --release -p tela-cli
target/release/tela paper --out "$out" --backend both "$@"
echo "report: $out/report.md"
