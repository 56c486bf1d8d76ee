#!/usr/bin/env bash
# Every symbol a vireskill C++ shared library exports belongs to the vireskill
# namespace (hidden visibility + src/vireskill.map): no standard-library
# template instances, no third-party code (OMPL, FCL, SQLite, nlohmann-json),
# no C symbols. Usage: check_library_exports.sh <lib.so>...
set -euo pipefail
status=0
for lib in "$@"; do
  exported=$(nm -D --defined-only --demangle "$lib" | awk '$2 ~ /^[TDBRVWiu]$/ {sub(/^[^ ]+ [^ ]+ /, ""); print}' \
             | grep -v '^_\(init\|fini\)$' || true)
  ours='^((typeinfo|typeinfo name|vtable|VTT|guard variable) for |(non-)?virtual thunk to |covariant return thunk to )?vireskill::'
  bad=$(grep -Ev "$ours" <<<"$exported" || true)
  count=$(grep -cE "$ours" <<<"$exported" || true)
  if [ -n "$bad" ]; then
    echo "FAIL: $lib exports $(wc -l <<<"$bad") symbols outside the vireskill namespace, e.g.:"
    echo "$bad" | head -15
    status=1
  elif [ "$count" -lt 10 ]; then
    echo "FAIL: $lib exports only $count vireskill symbols (is VIRESKILL_EXPORT defined?)"
    status=1
  else
    echo "$(basename "$lib"): $count exported symbols, all in the vireskill namespace"
  fi
done
exit $status
