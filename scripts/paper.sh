#!/usr/bin/env bash
# The main job: the paper's scenes end to end, on the CPU solver, both
# collision responses, with metrics, meshes and a run record per run.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh
out=${1:-out/paper}

cargo build --release -p tela-cli
tela=target/release/tela
for scene in paper-static paper-moving; do
  for method in reflect ray-sphere; do
    "$tela" run "$scene" --method "$method" --out "$out/$scene-$method"
  done
done
"$tela" run paper-static --no-offset --out "$out/paper-static-ray-sphere-no-offset"
echo "wrote $out"
