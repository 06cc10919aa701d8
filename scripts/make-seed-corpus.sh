#!/usr/bin/env bash
# Seed corpus for the fuzzers: the examples, valid requests of every profile
# type (tests/fuzz/seeds), every validation case, and the regression inputs.
# Usage: scripts/make-seed-corpus.sh OUT_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
out=$1
mkdir -p "$out"
i=0
for f in examples/*.json tests/fuzz/seeds/* tests/fuzz/regressions/*; do
  [ -f "$f" ] && cp "$f" "$out/seed-$((i++))"
done
while IFS=$'\t' read -r kind code field body; do
  case "$kind" in ''|'#'*) continue ;; esac
  printf '%s' "$body" > "$out/seed-$((i++))"
done < tests/validation_cases.tsv
echo "$i seeds in $out"
