# Sourced by the CLI integration scripts: fail, expect_error, expect_error_text.
fail() { echo "FAIL: $*" >&2; exit 1; }
# expect_error PATTERN command...: the command fails and its output matches PATTERN (grep's basic regex).
# expect_error_text TEXT command...: the same for a fixed string.
_expect_failure() {
  local mode="$1" want="$2"; shift 2
  local out rc=0
  out="$("$@" 2>&1)" || rc=$?
  [ "$rc" -ne 0 ] || fail "expected a failure from: $*"
  grep -q $mode -- "$want" <<<"$out" || fail "expected '$want' in: $out"
}
expect_error() { _expect_failure -G "$@"; }
expect_error_text() { _expect_failure -F "$@"; }
