#!/usr/bin/env bash
# Checks that a build for this machine's CPU (`-C target-cpu=native`, or CPU=x86-64-v3 …)
# computes what the baseline x86-64 build computes, bit for bit: the dynamics rows of the 1024
# bench states of sat7 (RNEA, CRBA, ABA, Jacobian, gravity, Coriolis; fixed and floating base,
# `crates/spacearm-dynamics/examples/bench_states.rs`) and the free-flying IME, DME and J*/H*
# sums of `crates/spacearm-capability/examples/ime_count.rs` (sat7 and 28-, 112-joint chains). Rust 1.95's LLVM once turned a
# parallel-axis product into wrong mass matrices with AVX2 enabled (README, "Building for your
# CPU"); run this before trusting a native build.
# Usage: bash scripts/check-native-build.sh        (CPU=x86-64-v3 bash … for another target)
set -euo pipefail
cd "$(dirname "$0")/.."
cpu="${CPU:-native}"
export CARGO_INCREMENTAL=0
out=target/native-check
mkdir -p "$out"
build() { # $1: target dir, $2: RUSTFLAGS
  RUSTFLAGS="$2" CARGO_TARGET_DIR="$1" cargo build --release --quiet -p spacearm-dynamics --example bench_states
  RUSTFLAGS="$2" CARGO_TARGET_DIR="$1" cargo build --release --quiet -p spacearm-capability --example ime_count
}
echo "== baseline build (target/) and -C target-cpu=$cpu ($out/build) =="
build target "${RUSTFLAGS:-}"
build "$out/build" "-C target-cpu=$cpu"
status=0
for base in fixed floating; do
  target/release/examples/bench_states --base "$base" "$out/baseline_$base.txt"
  "$out/build/release/examples/bench_states" --base "$base" "$out/native_$base.txt"
  if cmp -s "$out/baseline_$base.txt" "$out/native_$base.txt"; then
    echo "dynamics, $base base: identical on 1024 states"
  else
    echo "dynamics, $base base: DIFFERENT (diff $out/baseline_$base.txt $out/native_$base.txt)" >&2
    status=1
  fi
done
# sat7's 1024 bench states, then the 28- and 112-joint satellite chains (H*'s column Cholesky).
for spec in "ime6 1" "ime3 1" "kernel6 1" "kernel3 1" "jh 1" "terms 1" "kernel 1 28" "jh 1 112" "kernel 1 112"; do
  # shellcheck disable=SC2086
  a=$(target/release/examples/ime_count $spec)
  # shellcheck disable=SC2086
  b=$("$out/build/release/examples/ime_count" $spec)
  if [ "$a" = "$b" ]; then echo "capability $spec: identical ($a)"; else echo "capability $spec: DIFFERENT ($a vs $b)" >&2; status=1; fi
done
[ "$status" = 0 ] && echo "the -C target-cpu=$cpu build agrees with the baseline" || echo "the -C target-cpu=$cpu build does NOT agree with the baseline: do not use it" >&2
exit "$status"
