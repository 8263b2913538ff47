#!/usr/bin/env bash
# Regenerates the committed seed corpora of the fuzz targets (tests/fuzz/corpus/<target>/)
# with the project's own writers (tests/fuzz/make_seeds.cpp), from a host build:
#
#   tools/fuzz/make_seeds.sh [BUILD_DIR]     (default build/host; build it first)
#
# Only the generated seeds are replaced; inputs added by hand (reproducers of fixed bugs,
# named repro-*) stay.
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/host}
cmake --build "$build" --target fuzz_seeds >/dev/null
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$build/tests/fuzz/fuzz_seeds" "$tmp"
for dir in "$tmp"/*/; do
  target=$(basename "$dir")
  mkdir -p "tests/fuzz/corpus/$target"
  find "tests/fuzz/corpus/$target" -type f ! -name 'repro-*' -delete
  cp "$dir"/* "tests/fuzz/corpus/$target/"
done
ls -l tests/fuzz/corpus/*
