#!/usr/bin/env bash
# libvireskill_c.so exports only vsk_* functions (C linkage, no C++ symbols).
set -euo pipefail
lib="$1"
exported=$(nm -D --defined-only "$lib" | awk '$2 ~ /^[TDBRVW]$/ {print $3}' | grep -v '^_\(init\|fini\)$' || true)
bad=$(grep -v '^vsk_' <<<"$exported" || true)
count=$(grep -c '^vsk_' <<<"$exported" || true)
if [ -n "$bad" ]; then
  echo "FAIL: symbols other than vsk_* exported from $lib:"; echo "$bad" | head -20; exit 1
fi
[ "$count" -ge 20 ] || { echo "FAIL: only $count vsk_* symbols exported"; exit 1; }
echo "exports: $count vsk_* symbols, nothing else"
