#!/usr/bin/env bash
# Fuzzes tela's input parsers with cargo-fuzz (libFuzzer, nightly): the scene
# parser and validation, the checkpoint reader, the --view/camera parser and
# the --size parser,
# SECONDS each (default 60), starting from the committed seeds in
# fuzz/corpus/TARGET. New inputs go to target/fuzz-corpus/TARGET (not
# committed); a crash stops its target and is left in fuzz/artifacts/TARGET.
# Add each crash to fuzz/corpus/TARGET and as a regression test named after it.
#   scripts/fuzz.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh

seconds=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(scene checkpoint view size)
command -v cargo-fuzz >/dev/null 2>&1 || cargo install cargo-fuzz --locked
rustup toolchain list | grep -q '^nightly' || rustup toolchain install nightly --profile minimal

status=0
for t in "${targets[@]}"; do
  work="target/fuzz-corpus/$t"
  mkdir -p "$work"
  echo "fuzz: $t for ${seconds} s"
  dict=()
  [ -f "fuzz/dict/$t.dict" ] && dict=(-dict="dict/$t.dict")
  # -a: overflow checks and debug assertions on; no sanitizer (safe Rust; twice the executions).
  (cd fuzz && cargo +nightly fuzz run -a -s none ${CARGO_TARGET_DIR:+--target-dir "$CARGO_TARGET_DIR"} "$t" "../$work" "corpus/$t" -- \
    -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 -print_final_stats=1 "${dict[@]}") 2>&1 |
    tee "target/fuzz-$t.log" | grep -E '^(#[0-9]+ +DONE|stat::number_of_executed_units|stat::average_exec_per_sec|==[0-9]+==|SUMMARY|Test unit written)' || true
  if grep -qE 'Test unit written|panicked|SUMMARY: libFuzzer' "target/fuzz-$t.log"; then
    echo "fuzz: $t found a crash: see target/fuzz-$t.log and fuzz/artifacts/$t" >&2
    status=1
  fi
done
exit $status
