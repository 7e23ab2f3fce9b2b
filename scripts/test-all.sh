#!/usr/bin/env bash
# Runs every test of spacearm from a fresh clone: the Rust workspace (unit, integration,
# doc tests, benchmarks in test mode) and the example programs end to end.
# Usage: bash scripts/test-all.sh
set -euo pipefail
cd "$(dirname "$0")/.."

command -v cargo >/dev/null || { echo "cargo is required (Rust 1.89 or newer)" >&2; exit 1; }

echo "== cargo test (workspace: unit, integration, doc tests) =="
cargo test --workspace

echo "== benchmarks compile and run once (criterion test mode) =="
cargo test --workspace --benches

echo "== examples end to end =="
out=target/ci
mkdir -p "$out"
cargo run --release --quiet --example jumping_leg -- --json --out "$out/jumping_leg" > "$out/jumping_leg.json"
python3 scripts/check_example_json.py "$out/jumping_leg.json" \
  fig3.ime.along_x fig3.ime.along_z fig3.dme.along_x fig3.dme.along_z fig3.mfe.along_x fig3.mfe.along_z \
  fig4.phi1 fig4.ime_z fig4.peak_phi1 fig5.dme_z
for f in fig3 fig4 fig5 fig6 fig7; do
  test -s "$out/jumping_leg/$f.svg" || { echo "missing $out/jumping_leg/$f.svg" >&2; exit 1; }
done
echo "examples: 1 passed, 0 failed"
