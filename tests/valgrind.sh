#!/usr/bin/env bash
# A short form of the randomized FMI test (tests/fuzz_fmi.rs) under valgrind memcheck: the
# release shared library driven by seeded call sequences; fails on any memcheck error or a
# definite leak. About a minute here. Usage: bash tests/valgrind.sh [SEQUENCES] (default 40)
set -euo pipefail
cd "$(dirname "$0")/.."
n="${1:-40}"
if ! command -v valgrind >/dev/null; then
  echo "valgrind is missing: installing Debian's valgrind"
  sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"
  DEBIAN_FRONTEND=noninteractive $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq valgrind >/dev/null
fi
# The library under test: GEARMESH_SO (tests/run_all.sh sets the shipped binary), else a
# release build of this checkout.
so="${GEARMESH_SO:-}"
if [ -z "$so" ]; then
  cargo build --release --lib --quiet
  so="$PWD/target/release/libgearmesh.so"
fi
# The test binary (its own code is small; the library under test is the release build).
exe=$(cargo test --test fuzz_fmi --no-run --message-format=json 2>/dev/null \
  | python3 -c 'import json,sys
for l in sys.stdin:
    m = json.loads(l)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "fuzz_fmi" and m.get("executable"):
        print(m["executable"])')
log=$(mktemp)
trap 'rm -f "$log"' EXIT
GEARMESH_FUZZ_CHILD="$so" GEARMESH_FUZZ_FIRST=1 GEARMESH_FUZZ_COUNT="$n" \
  valgrind --tool=memcheck --error-exitcode=3 --leak-check=full --show-leak-kinds=definite \
  --errors-for-leak-kinds=definite --log-file="$log" \
  "$exe" --exact fuzz_child --nocapture --test-threads=1 | tail -1
grep -E "ERROR SUMMARY|definitely lost" "$log" || true
grep -q "ERROR SUMMARY: 0 errors" "$log"
echo "valgrind: $n sequences, no errors, no definite leaks"
