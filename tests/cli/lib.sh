# Helpers shared by the CLI test scripts (sourced). Needs $work.
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
pass() { echo "ok: $*"; }

# expect_exit CODE NAME -- command...   (stdout+stderr kept in $work/out.txt)
expect_exit() {
  local code="$1" name="$2"; shift 3
  "$@" > "$work/out.txt" 2>&1
  local got=$?
  if [ "$got" -ne "$code" ]; then
    fail "$name: exit $got, expected $code"; sed 's/^/    /' "$work/out.txt" >&2; return 1
  fi
  pass "$name"
}
# expect_text NAME TEXT: the last command's output contains TEXT
expect_text() {
  local name="$1" text="$2"
  if grep -qF -- "$text" "$work/out.txt"; then pass "$name"; else
    fail "$name: output lacks '$text'"; sed 's/^/    /' "$work/out.txt" >&2; fi
}

# plan_part FILE: what must not change between two plans of one seed (the
# grasps and joint waypoints; timings may)
plan_part() {
  python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); print(json.dumps([j["found"], j["grasps"], j["steps"], j["seed"]]))' "$1"
}
