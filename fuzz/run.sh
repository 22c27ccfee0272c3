#!/usr/bin/env bash
# Fuzzes every reader for SECONDS each (default 120), two at a time, from the committed seeds.
# Needs cargo-fuzz (`cargo install cargo-fuzz`); RUSTC_BOOTSTRAP lets the stable toolchain
# accept the sanitizer flags cargo-fuzz passes.
set -euo pipefail
cd "$(dirname "$0")"
seconds=${1:-120}
export RUSTC_BOOTSTRAP=1
run() {
  mkdir -p "corpus/$1"
  cargo fuzz run -O "$1" "corpus/$1" "seeds/$1" -- -max_total_time="$seconds" -max_len=65536 -timeout=10 \
    > "corpus/$1.log" 2>&1 && echo "$1: no crash in ${seconds}s ($(grep -o 'cov: [0-9]*' "corpus/$1.log" | tail -1))" \
    || { echo "$1: FAILED, see fuzz/corpus/$1.log"; return 1; }
}
status=0
for pair in "npy ply" "text obj" "off binvox" "ssd"; do
  set -- $pair
  run "$1" & a=$!
  if [ $# -gt 1 ]; then run "$2" & b=$!; wait $b || status=1; fi
  wait $a || status=1
done
exit $status
