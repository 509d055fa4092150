#!/usr/bin/env bash
# End-to-end tests of `climbsim plan`: exit codes, plan.json, determinism.
# usage: plan_cli_test.sh PATH_TO_CLIMBSIM
set -uo pipefail
bin="$1"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

expect_exit 0 "plan --help" -- "$bin" plan --help
expect_text "plan --help documents --members" "--members"
expect_exit 0 "help lists plan" -- "$bin" --help
expect_text "help lists plan" "plan"

# a plan on the true truss; the same seed in another process, the same plan
expect_exit 0 "plan ladder" -- "$bin" plan ladder --out "$work/p1" --seed 3
expect_text "plan summary" "steps over"
grep -q '"found": true' "$work/p1/plan.json" && pass "plan.json says found" || fail "plan.json: not found"
for key in grasps steps waypoints statistics ompl_calls graph_nodes seed; do
  grep -q "\"$key\"" "$work/p1/plan.json" && pass "plan.json has $key" || fail "plan.json lacks $key"
done
expect_exit 0 "plan ladder again" -- "$bin" plan ladder --out "$work/p2" --seed 3
[ "$(plan_part "$work/p1/plan.json")" = "$(plan_part "$work/p2/plan.json")" ] \
  && pass "same seed, same plan across processes" || fail "plans differ for one seed"

# --seed is the scenario's seed, as for `run`: a generator without a seed of
# its own builds that seed's truss (so --seed 2 plans what `seed: 2` in the
# file plans, and another truss than --seed 1)
cat > "$work/gen.yaml" <<'Y'
truss:
  generator: {type: random, members: 6}
Y
(cat "$work/gen.yaml"; echo "seed: 2") > "$work/gen2.yaml"
goal_part() {
  python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); print(json.dumps([j["goal"], j["found"], j["grasps"], j["steps"]]))' "$1"
}
expect_exit 0 "plan a generated truss, --seed 1" -- "$bin" plan "$work/gen.yaml" --seed 1 --out "$work/g1"
expect_exit 0 "plan a generated truss, --seed 2" -- "$bin" plan "$work/gen.yaml" --seed 2 --out "$work/g2"
expect_exit 0 "plan a generated truss, seed: 2 in the file" -- "$bin" plan "$work/gen2.yaml" --out "$work/g2f"
[ "$(goal_part "$work/g2/plan.json")" = "$(goal_part "$work/g2f/plan.json")" ] \
  && pass "--seed 2 plans the truss of seed 2" || fail "--seed 2 and seed: 2 differ"
[ "$(goal_part "$work/g1/plan.json")" != "$(goal_part "$work/g2/plan.json")" ] \
  && pass "--seed 1 and --seed 2 plan different trusses" || fail "--seed did not change the truss"

# --members: the same truss from a file gives a plan too
"$bin" scene ladder --out "$work/scene" > /dev/null 2>&1
expect_exit 0 "plan on a truss.json" -- "$bin" plan ladder --members "$work/scene/truss.json" --out "$work/p3" --seed 3
grep -q "\"model_source\": \"$work/scene/truss.json\"" "$work/p3/plan.json" \
  && pass "plan.json names the model" || fail "plan.json lacks the model source"

# no plan is a result: exit 0, the reason in plan.json
cat > "$work/far.yaml" <<'Y'
truss:
  members:
    - {id: m0, a: [0, 0, 0.3], b: [0, 0, 1.5], radius: 0.025}
    - {id: m1, a: [5, 0, 0.3], b: [5, 0, 1.5], radius: 0.025}
robot:
  start: {member: m0, angle: 0}
goal: {member: m1}
Y
expect_exit 0 "unreachable goal exits 0" -- "$bin" plan "$work/far.yaml" --out "$work/far"
expect_text "no plan is reported" "no plan"
grep -q '"found": false' "$work/far/plan.json" && pass "plan.json says not found" || fail "plan.json: found?"
grep -q "goal unreachable" "$work/far/plan.json" && pass "plan.json gives the reason" || fail "plan.json lacks the reason"

# a truss model without the start member: a result too
cat > "$work/other.json" <<'J'
{"members": [{"id": "x0", "a": [0, 0, 0.3], "b": [0, 0, 1.5], "radius": 0.025}], "linkers": []}
J
expect_exit 0 "model without the start member exits 0" -- "$bin" plan ladder --members "$work/other.json" --out "$work/other"
grep -q "start member 'rung0' is not in the truss model" "$work/other/plan.json" \
  && pass "missing start member explained" || fail "missing start member not explained"

# bad input: exit 2, a clear message, nothing written
echo '{"members": [' > "$work/broken.json"
expect_exit 2 "broken truss.json" -- "$bin" plan ladder --members "$work/broken.json" --out "$work/b1"
expect_text "broken truss.json is named" "broken.json"
[ -e "$work/b1" ] && fail "bad input left output" || pass "bad input left nothing"
expect_exit 2 "missing truss.json" -- "$bin" plan ladder --members "$work/none.json" --out "$work/b2"
expect_text "missing truss.json is named" "none.json"
expect_exit 2 "missing scenario" -- "$bin" plan "$work/none.yaml" --out "$work/b3"
expect_text "missing scenario is named" "none.yaml"
expect_exit 2 "negative seed" -- "$bin" plan ladder --out "$work/b4" --seed -1
expect_text "negative seed explained" "expected an integer in 0..4294967295"
expect_exit 2 "bad time limit" -- "$bin" plan ladder --out "$work/b5" --time-limit 0
expect_text "bad time limit explained" "--time-limit 0"
expect_exit 2 "bad check budget" -- "$bin" plan ladder --out "$work/b6" --max-checks 0
expect_text "bad check budget explained" "expected an integer in 1..1000000000"
# a budget too small for any step: no plan, and the reason says so
expect_exit 0 "tiny check budget exits 0" -- "$bin" plan ladder --out "$work/tiny" --max-checks 50
grep -q "budget of 50 validity checks" "$work/tiny/plan.json" \
  && pass "the spent budget is the reason" || fail "tiny budget: reason missing"
expect_exit 2 "plan needs --out" -- "$bin" plan ladder

if [ "$failures" -ne 0 ]; then echo "$failures plan CLI check(s) failed" >&2; exit 1; fi
echo "all plan CLI checks passed"
