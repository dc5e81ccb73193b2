#!/usr/bin/env bash
# All tests of GearMesh: packaging and validation of the FMU, lints, Rust unit and
# integration tests (nextest), a short seeded fuzz under valgrind, and the Python tests on the
# packaged FMU (pytest + fmpy).
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== package and validate dist/GearMesh.fmu"
python3 package.py --no-run

echo "== cargo fmt --check, clippy"
cargo fmt --all -- --check
cargo clippy --all-targets -- -D warnings

# The tests that load the shared library take the shipped binary (the one in the FMU).
export GEARMESH_SO="$PWD/target/x86_64-unknown-linux-gnu/release/libgearmesh.so"

echo "== Rust tests (nextest)"
cargo nextest run --no-fail-fast

echo "== randomized FMI call sequences under valgrind memcheck (short, seeded)"
bash tests/valgrind.sh

echo "== Python tests on the packaged FMU"
.venv/bin/python -m pytest -q tests/python
