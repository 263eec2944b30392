# Fault-injection helpers, shared by faults.sh and train_faults.sh (sourced
# after common.bash; each case ends refused or recovered, counted here).
tried=0 refused=0 recovered=0

# snapshot: every path under $tmp with the checksum of every file (a run
# directory's .lock aside, which a refused process may take and release), so
# that a refusal can be shown to have written nothing and changed nothing.
snapshot() {
  find "$tmp" -not -name .lock | sort
  find "$tmp" -type f -not -name .lock -print0 | sort -z | xargs -0 -r md5sum
}

# refused WHAT WORD CMD...: CMD must exit non-zero within 60 s (the --size 1500 grid world
# alone takes 30 s to build on a loaded 2-core machine) with one line
# on stderr matching WORD (a grep pattern naming the problem), leave every
# file under $tmp as it was (its inputs unchanged) and add none (no output,
# no temporary, no directory).
refused() {
  local what="$1" word="$2"; shift 2
  tried=$((tried + 1))
  local err rc before
  before=$(snapshot)
  err=$(timeout 60 "$@" 2>&1 >/dev/null); rc=$?
  [ $rc -ne 0 ] || fail "$what: exit 0 for: $*"
  [ $rc -ne 124 ] || fail "$what: still running after 60 s: $*"
  [ $rc -lt 128 ] || fail "$what: killed by signal $((rc - 128)) (a crash): $*"
  [ "$(printf '%s\n' "$err" | wc -l)" -eq 1 ] || fail "$what: error is not one line: $err"
  printf '%s' "$err" | grep -q -- "$word" || fail "$what: error does not name '$word': $err"
  [ "$(snapshot)" = "$before" ] || fail "$what: the refused command wrote or changed files: $(diff <(echo "$before") <(snapshot) | head -5)"
  refused=$((refused + 1))
  echo "refused: $what -> $err"
}

# no_temporaries: no "*.tmp.*" file anywhere under $tmp (checkpoint folders included).
no_temporaries() {
  local left; left=$(find "$tmp" -name '*.tmp.*')
  [ -z "$left" ] || fail "a temporary file was left behind: $left"
}

# same_set: common.bash.

# flip FILE OFFSET / truncate FILE LENGTH, in place.
flip() { /usr/bin/python3 -c 'import sys; p,o=sys.argv[1],int(sys.argv[2]); b=bytearray(open(p,"rb").read()); o%=len(b); b[o]^=0x5a; open(p,"wb").write(b)' "$1" "$2"; }
cut_to() { /usr/bin/python3 -c 'import sys; p,n=sys.argv[1],int(sys.argv[2]); b=open(p,"rb").read(); open(p,"wb").write(b[:n%len(b)])' "$1" "$2"; }
size_of() { stat -c %s "$1"; }
# section NAME: prints the counts of the section before and starts NAME.
section() {
  [ -n "${sec:-}" ] && echo "section $sec: $((tried - t0)) tried, $((refused - r0)) refused, $((recovered - c0)) recovered"
  sec="$1" t0=$tried r0=$refused c0=$recovered
}

# recovered WHAT: counts a case whose rerun gave exactly the reference bytes.
recovered() {
  tried=$((tried + 1)) recovered=$((recovered + 1))
  echo "recovered: $1"
}

# fault_totals: the closing counts; fails unless every case was refused or recovered.
fault_totals() {
  section ""
  wrong=$((tried - refused - recovered))
  echo "fault cases: $tried tried, $refused refused, $recovered recovered, $wrong wrong"
  [ $wrong -eq 0 ] || fail "$wrong cases neither refused nor recovered"
}
