#!/usr/bin/env bash
# Builds the `spacearm` Python wheel (release mode) and runs its pytest suite against Pinocchio.
# From a fresh clone: creates a venv in target/venv (reused when present), installs maturin,
# numpy, pytest, matplotlib, pin, example-robot-data, mujoco, scipy, pycapacity and, for spacearm.maps and the
# `spacearm` command, dask[distributed], xarray and zarr; builds the wheel with maturin into
# target/wheels, installs it, runs python/tests. Idempotent; a second run rebuilds only what
# changed. Usage: bash scripts/test-python.sh [pytest args...]
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"

command -v cargo >/dev/null || { echo "cargo is required (Rust 1.89 or newer)" >&2; exit 1; }
python="${PYTHON:-python3}"
command -v "$python" >/dev/null || { echo "$python is required (CPython >= 3.9)" >&2; exit 1; }

venv="$root/target/venv"
if [ ! -x "$venv/bin/python" ]; then
  echo "== creating $venv =="
  "$python" -m venv "$venv"
fi
py="$venv/bin/python"

echo "== Python dependencies =="
"$py" -m pip install --quiet --disable-pip-version-check \
  "maturin>=1.9.4,<2" numpy pytest matplotlib pin example-robot-data mujoco scipy pycapacity \
  "dask[distributed]" xarray zarr

echo "== building the wheel (maturin, release) =="
rm -f "$root"/target/wheels/spacearm-*.whl
(cd python && "$venv/bin/maturin" build --release --interpreter "$py" --out "$root/target/wheels" --quiet)
"$py" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps "$root"/target/wheels/spacearm-*.whl

echo "== pytest (python/tests) =="
# Run from the repository root so that `import spacearm` finds the installed wheel, not the
# source folder python/spacearm; Pinocchio must be there (no silent skips).
export SPACEARM_REQUIRE_PINOCCHIO=1
export MPLBACKEND=Agg
"$venv/bin/pytest" "$root/python/tests" -q -p no:cacheprovider "$@"
