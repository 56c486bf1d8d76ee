#!/usr/bin/env bash
# The C ABI may only grow: abidiff of the built libvireskill_c.so against the
# checked-in baseline (capi/abi/libvireskill_c.abi) fails on an incompatible
# change — a removed or changed function, a struct whose fields moved or
# shrank. Additions pass (reported). docs/c-api.md, "Versioning", says how to
# update the baseline.
#   check_abi.sh LIBRARY HEADERS_DIR
set -uo pipefail
lib="$1"; headers="$2"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
command -v abidiff >/dev/null || { echo "abidiff missing: apt-get install abigail-tools (scripts/setup does)"; exit 1; }
current="$(mktemp)"
trap 'rm -f "$current"' EXIT
abidw --exported-interfaces-only --headers-dir "$headers" --drop-private-types \
  --no-show-locs --no-comp-dir-path --no-corpus-path --suppressions "$here/opaque_handles.suppr" "$lib" > "$current" || exit 1
report="$(abidiff --suppressions "$here/opaque_handles.suppr" "$here/libvireskill_c.abi" "$current")"
rc=$?
echo "$report"
# abidiff's exit status is a bit field: 1 error, 2 usage, 4 ABI change, 8 incompatible change.
if (( rc & 3 )); then echo "abidiff failed to run (status $rc)"; exit 1; fi
if (( rc & 8 )); then echo "FAIL: incompatible change to the C ABI (see above)"; exit 1; fi
if (( rc & 4 )); then
  # Only additions are compatible: no removed or changed function or variable
  # (a changed struct shows up as a changed function that takes it).
  if grep -Eq '(Functions|Variables) changes summary: ([1-9][0-9]* Removed|0 Removed, [1-9][0-9]* Changed)' <<<"$report"; then
    echo "FAIL: a function or variable of the C ABI was removed or changed (see above)"
    exit 1
  fi
  echo "the C ABI grew (additions only); update the baseline when the change is released"
fi
echo "C ABI compatible with the baseline"
exit 0
