# Shared by the CLI test scripts (sourced, not run: the test runner takes *.sh
# only). Each script sets taskgeo="$1" first.

fail() { echo "FAIL: $*"; exit 1; }

# expect_error WHAT ARGS...: `taskgeo ARGS` must exit non-zero with exactly one
# line on stderr (left in last_error).
expect_error() {
  local what="$1"; shift
  last_error=$("$taskgeo" "$@" 2>&1 >/dev/null) && fail "$what: exit code 0 for: $*"
  [ "$(printf '%s\n' "$last_error" | wc -l)" -eq 1 ] || fail "$what: error is not one line: $last_error"
  echo "ok: $what -> $last_error"
}

# expect_error_naming WORD ARGS...: the same, and the line must contain WORD.
expect_error_naming() {
  local word="$1"; shift
  expect_error "$word" "$@"
  printf '%s' "$last_error" | grep -q -- "$word" || fail "error does not name '$word': $last_error"
}

# same_set A B: the 2-D field sets A.* and B.* hold identical bytes.
same_set() {
  local a="$1" b="$2" ext
  for ext in npy axis0.npy axis1.npy gain.npy grad.npy accuracy.npy status.npy csv json; do
    cmp -s "$a.$ext" "$b.$ext" || return 1
  done
}

# json_field KEY: the value of KEY in the JSON object on stdin.
json_field() { /usr/bin/python3 -c 'import json, sys; print(json.load(sys.stdin)[sys.argv[1]])' "$1"; }
