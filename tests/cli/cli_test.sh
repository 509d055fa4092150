#!/usr/bin/env bash
# End-to-end tests of the climbsim CLI: exit codes, outputs, bad input.
# usage: cli_test.sh PATH_TO_CLIMBSIM [release|sanitized]
set -uo pipefail
bin="$1"
kind="${2:-release}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

# libEGL must never be linked in: MuJoCo's GL loader would prefer it and
# fail to make its context (platform-notes)
if readelf -d "$bin" | grep -q "libEGL"; then fail "climbsim links libEGL"; else pass "no libEGL in NEEDED"; fi

# --help everywhere
expect_exit 0 "help" -- "$bin" --help
expect_text "help lists scene" "scene"
expect_text "help lists run" "run"
expect_exit 0 "scene --help" -- "$bin" scene --help
expect_text "scene --help documents --out" "--out"
expect_exit 0 "run --help" -- "$bin" run --help
expect_exit 2 "no subcommand is a usage error" -- "$bin"
expect_exit 2 "unknown option is a usage error" -- "$bin" scene exp1 --out "$work/x" --bogus

# scene writes a self-contained MJCF and the ground truth
expect_exit 0 "scene exp1" -- "$bin" scene exp1 --out "$work/scene"
[ -s "$work/scene/scene.xml" ] && pass "scene.xml written" || fail "scene.xml missing"
[ -s "$work/scene/truss.json" ] && pass "truss.json written" || fail "truss.json missing"
if command -v mujoco-compile > /dev/null; then
  (cd "$work/scene" && mujoco-compile scene.xml scene.mjb > /dev/null 2>&1) \
    && pass "scene.xml loads in mujoco-compile" || fail "mujoco-compile rejected scene.xml"
fi
members=$(grep -c '"id": "' "$work/scene/truss.json")
[ "$members" -ge 5 ] && pass "truss.json lists members and linkers" || fail "truss.json has $members ids"
# same scenario twice → byte-identical outputs
expect_exit 0 "scene exp1 again" -- "$bin" scene exp1 --out "$work/scene2"
cmp -s "$work/scene/scene.xml" "$work/scene2/scene.xml" && pass "scene.xml is deterministic" \
  || fail "scene.xml differs between runs"
# rerunning into the same folder replaces it; a foreign folder is refused
expect_exit 0 "scene replaces its own output" -- "$bin" scene exp1 --out "$work/scene"
mkdir -p "$work/mine" && echo keep > "$work/mine/notes.txt"
expect_exit 2 "scene refuses a foreign folder" -- "$bin" scene exp1 --out "$work/mine"
expect_text "refusal says why" "climbsim did not write"
[ -f "$work/mine/notes.txt" ] && pass "foreign folder untouched" || fail "foreign folder changed"

# dataset: a TUM RGB-D folder, deterministic for a seed
expect_exit 0 "dataset exp1" -- "$bin" dataset exp1 --out "$work/ds" --frames 3
expect_text "dataset summary" "3 frames"
for f in depth.txt groundtruth.txt intrinsics.json truss.json meta.json mask.txt; do
  [ -s "$work/ds/$f" ] && pass "dataset has $f" || fail "dataset lacks $f"
done
[ "$(grep -vc '^#' "$work/ds/depth.txt")" -eq 3 ] && pass "depth.txt lists 3 frames" \
  || fail "depth.txt does not list 3 frames"
[ "$(ls "$work/ds/depth" | wc -l)" -eq 3 ] && pass "3 depth PNGs" || fail "depth PNG count"
expect_exit 0 "dataset exp1 again" -- "$bin" dataset exp1 --out "$work/ds2" --frames 3 --masks
diff -r "$work/ds/depth" "$work/ds2/depth" > /dev/null && pass "same seed, same PNG bytes" \
  || fail "depth PNGs differ between identical runs"
expect_exit 0 "dataset other seed, no masks" -- "$bin" dataset exp1 --out "$work/ds3" --frames 3 --seed 99 --no-masks
[ -e "$work/ds3/mask.txt" ] && fail "--no-masks wrote masks" || pass "--no-masks leaves the masks out"
diff -r "$work/ds/depth" "$work/ds3/depth" > /dev/null && fail "another seed gave the same PNGs" \
  || pass "another seed, other noise"
expect_exit 2 "dataset --frames 0 is refused" -- "$bin" dataset exp1 --out "$work/ds4" --frames 0
[ -e "$work/ds4" ] && fail "refused dataset left a folder" || pass "refused dataset left nothing"
cat > "$work/blind.yaml" <<'Y'
truss:
  members:
    - {id: m0, a: [0, 0, 0.1], b: [0, 0, 1.5], radius: 0.02}
robot:
  start: {member: m0, angle: 1.5708}
goal: {point: [0, 0, 1]}
sensor:
  trajectory: {type: orbit, target: [40, 40, 1], radius: 2.0, frames: 2}
Y
expect_exit 0 "dataset that never sees the truss" -- "$bin" dataset "$work/blind.yaml" --out "$work/blind"
expect_text "blind trajectory warns" "warning: the camera never sees the truss"

# progress: a self-rewriting line on a terminal, plain lines otherwise
if command -v script > /dev/null; then
  script -qec "$bin dataset exp1 --out $work/tty --frames 4 --noise none" /dev/null > "$work/tty.txt" 2>&1
  grep -q $'\r' "$work/tty.txt" && pass "progress rewrites its line on a TTY" \
    || fail "no carriage return in the TTY progress"
fi
"$bin" dataset exp1 --out "$work/notty" --frames 4 --noise none > /dev/null 2> "$work/notty.txt"
grep -q $'\r' "$work/notty.txt" && fail "carriage returns without a TTY" \
  || pass "plain progress lines without a TTY"
grep -q "dataset: 4/4 frames" "$work/notty.txt" && pass "plain progress reaches 4/4" \
  || fail "plain progress lacks 4/4"

# an interrupted dataset leaves nothing: not the final name, not the staging folder
"$bin" dataset exp2 --out "$work/killed" --frames 100000 > /dev/null 2>&1 &
pid=$!
sleep 2
kill -TERM $pid
wait $pid
code=$?
[ "$code" -eq 143 ] && pass "SIGTERM exits 143" || fail "SIGTERM exit $code, expected 143"
if [ -e "$work/killed" ] || ls -a "$work" | grep -q "killed.partial"; then
  fail "interrupted dataset left files behind"
else pass "interrupted dataset left nothing"; fi

# unknown subcommands and bad option values are usage errors
expect_exit 2 "unknown subcommand" -- "$bin" frobnicate
expect_text "unknown subcommand is named" "unknown subcommand 'frobnicate'"
expect_exit 2 "negative --frames" -- "$bin" dataset exp1 --out "$work/neg" --frames -7
expect_text "negative --frames explained" "expected 1..100000 frames"
expect_exit 2 "negative --seed" -- "$bin" run exp1 --out "$work/neg" --seed -3
expect_text "negative --seed explained" "expected an integer in 0..4294967295"

# run: the whole loop. With the true truss (no scan) and with the TEM model
# of a CI-sized scan (the first 12 frames of exp1's 30), exp1 climbs to its
# goal; planning and execution are deterministic for a seed. The planner's
# wall-clock limit is raised to 600 s so that its deterministic budgets end
# the search even under the sanitizers beside other tests (at the default
# 60 s a loaded sanitizer run stopped on the clock after 133 expansions)
tl=(--time-limit 600)
expect_exit 0 "run exp1 --model truth" -- "$bin" run exp1 --out "$work/run_truth" --model truth "${tl[@]}"
expect_text "truth run reaches the goal" "outcome: success"
grep -q '"outcome": "success"' "$work/run_truth/report.json" && pass "truth report: success" \
  || fail "truth report.json lacks success"
[ ! -e "$work/run_truth/scan" ] && pass "truth run does not scan" || fail "truth run wrote a scan"
expect_exit 0 "run exp1 --model tem (12 frames)" -- "$bin" run exp1 --out "$work/run" --model tem --frames 12 "${tl[@]}"
cp "$work/out.txt" "$work/run/stdout.txt"
expect_text "tem run reaches the goal" "outcome: success"
expect_text "run prints the report path" "report: $work/run/report.json"
[ -s "$work/run/scan/depth.txt" ] && pass "run keeps its scan as a dataset" || fail "run wrote no scan/depth.txt"
[ -s "$work/run/cloud.pcd" ] && pass "run writes the map" || fail "run wrote no cloud.pcd"
[ -s "$work/run/model/members.json" ] && pass "run writes the TEM model" || fail "run wrote no model/members.json"
grep -q "TEM      length error" "$work/run/stdout.txt" && pass "run prints the TEM errors" || fail "run summary lacks TEM"
python3 - "$work/run/report.json" "$work/run/plan.json" <<'PY' && pass "report.json and plan.json hold the loop" || fail "report.json/plan.json incomplete"
import json, sys
r = json.load(open(sys.argv[1])); p = json.load(open(sys.argv[2]))
assert r["outcome"] == "success" and r["failure"] is None, r["failure_reason"]
assert r["model_source"] == "tem" and r["seed"] == 1
assert r["modelling"]["recall"] == 1.0
assert r["plan"]["found"] and r["plan"]["steps"] == len(p["steps"]) > 0
e = r["execution"]
assert e["steps_executed"] == r["plan"]["steps"]
# every grasp closed within the 10 mm capture tolerance of a true axis
assert all(s["radial_offset"] <= 0.010 for s in e["steps"])
for k in ("scan", "map", "model", "plan", "execute", "total"):
    assert r["timings"][k] >= 0, k
assert "ompl" in r["versions"] and "mujoco" in r["versions"]
PY
# the same seed again (Release only: under the sanitizers the same code,
# a minute and a half slower)
if [ "$kind" = release ]; then
  expect_exit 0 "run again" -- "$bin" run exp1 --out "$work/run_again" --model tem --frames 12 "${tl[@]}"
  [ "$(plan_part "$work/run/plan.json")" = "$(plan_part "$work/run_again/plan.json")" ] \
    && cmp -s "$work/run/model_truss.json" "$work/run_again/model_truss.json" \
    && pass "same seed, same model and plan" || fail "model or plan differs between two runs of one seed"
fi
# online, filmed: the TEM model with the member the robot holds, put in
# from its gripper (the true start grasp lies on that member's axis); the
# execution as an MP4 with the model drawn over the truth (5 frames per
# second at twice real time keeps the test short). One run for both: a
# climb under the sanitizers takes over a minute.
expect_exit 2 "run --video-speed 0" -- "$bin" run exp1 --out "$work/neg" --video --video-speed 0
expect_text "the bad speed is named" "--video-speed 0"
expect_exit 0 "run exp1 --model online (12 frames) --video" -- "$bin" run exp1 --out "$work/run_online" --model online --frames 12 --video --video-fps 5 --video-speed 2 "${tl[@]}"
expect_text "run says where the video is" "video: $work/run_online/climb.mp4"
expect_text "online run prints the held member" "on the gripper's axis"
python3 - "$work/run_online/report.json" "$work/run_online/plan.json" <<'PY' && pass "online: the start grasp on the held member's axis" || fail "online: held member missing or off the grasp"
import json, sys
r = json.load(open(sys.argv[1])); p = json.load(open(sys.argv[2]))
h = r["modelling"]["held"]
assert r["model_source"] == "online" and h is not None
assert p["start_match"]["found"] and p["start_match"]["member"] == h["member"]
# the axis is the grasp's own: the offset is rounding only
assert p["start_match"]["offset"] < 1e-9, p["start_match"]["offset"]
PY
frames=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames,width,height -of csv=p=0 "$work/run_online/climb.mp4" 2>/dev/null)
python3 - "$frames" "$work/run_online/report.json" <<'PY' && pass "climb.mp4 is a 640x480 H.264 video of the whole climb" || fail "climb.mp4: ffprobe says '$frames'"
import json, sys
w, h, n = (int(x) for x in sys.argv[1].split(","))
r = json.load(open(sys.argv[2]))
sim = r["execution"]["simulated_seconds"]
# one frame every 2 / 5 = 0.4 simulated seconds from the start, the first
# included
assert (w, h) == (640, 480), (w, h)
assert r["video"]["fps"] == 5 and r["video"]["speed"] == 2, r["video"]
assert n == r["video"]["frames"] and abs(n - (sim / 0.4 + 1)) <= 2, (n, sim)
PY
# eval + report: two truth runs of the ladder (the quickest shipped climb)
# in two processes, then the summary
expect_exit 0 "eval ladder seeds 1..2" -- "$bin" eval ladder --seeds 1..2 --models truth --jobs 2 --out "$work/ev"
expect_text "eval counts the runs" "[2/2]"
[ -s "$work/ev/runs/ladder__s1__truth.json" ] && [ -s "$work/ev/runs/ladder__s2__truth.json" ] \
  && pass "eval writes one result per run" || fail "eval results missing"
expect_exit 2 "eval refuses existing results without --resume" -- "$bin" eval ladder --seeds 1..2 --models truth --out "$work/ev"
expect_exit 0 "eval --resume has nothing to do" -- "$bin" eval ladder --seeds 1..2 --models truth --out "$work/ev" --resume
expect_exit 2 "eval rejects an unknown model" -- "$bin" eval exp1 --seeds 1 --models truth,oracle --out "$work/ev2"
expect_text "eval names the allowed models" "truth, initial, tem, online"
expect_exit 0 "report" -- "$bin" report "$work/ev"
python3 - "$work/ev/summary.json" <<'PY' && pass "summary.json: 2 truth runs, 2 successes" || fail "summary.json wrong"
import json, sys
m = json.load(open(sys.argv[1]))["models"]["truth"]
assert m["runs"] == 2 and m["successes"] == 2 and m["rate"] == 1.0, m
lo, hi = m["ci95"]
assert 0.34 < lo < 0.35 and hi == 1.0, m["ci95"]  # Wilson 2/2: [0.3424, 1]
PY
[ -s "$work/ev/summary.csv" ] && [ -s "$work/ev/summary.md" ] && pass "report writes csv and md" || fail "report outputs missing"
expect_exit 2 "report of a folder without results" -- "$bin" report "$work/run"

ls "$work" | grep -q "partial" && fail "a partial output was left behind" || pass "no partial outputs left"

expect_exit 2 "run --frames 0" -- "$bin" run exp1 --out "$work/neg" --frames 0
expect_exit 2 "run --model bogus" -- "$bin" run exp1 --out "$work/neg" --model bogus

# map: a dataset fused into a cloud
expect_exit 0 "map exp1 dataset" -- "$bin" map "$work/ds" --out "$work/c.pcd"
expect_text "map summary" "3 frames"
[ -s "$work/c.pcd" ] && pass "map writes the PCD" || fail "map wrote no c.pcd"
expect_exit 0 "map again" -- "$bin" map "$work/ds" --out "$work/c2.pcd"
cmp -s "$work/c.pcd" "$work/c2.pcd" && pass "map is deterministic" || fail "map output differs between runs"
[ "$(grep -vc '^#' "$work/trajectory.txt")" = 3 ] && pass "map writes trajectory.txt beside the cloud" || fail "no 3-pose trajectory.txt beside c.pcd"
expect_exit 0 "map with drifting odometry and ICP" -- "$bin" map "$work/ds" --out "$work/c3.ply" --poses odometry --icp --fusion voxel --trajectory "$work/odo.txt"
expect_text "map reports the aligned trajectory error" "after Horn's rigid alignment"
expect_text "map says why there is no RPE per second" "RPE per second none (the trajectory lasts"
expect_text "map measures the cloud against truss.json" "distance to the true surfaces: median"
# the estimate differs from the truth (drift), so the two trajectories differ
cmp -s "$work/odo.txt" "$work/trajectory.txt" && fail "odometry trajectory equals the true one" || pass "map --trajectory writes the estimated poses"
expect_exit 0 "map with TSDF fusion" -- "$bin" map "$work/ds" --out "$work/c6.pcd" --fusion tsdf
expect_text "map names the fusion" "after tsdf fusion"
expect_exit 2 "ICP with TSDF fusion is refused" -- "$bin" map "$work/ds" --out "$work/c7.pcd" --fusion tsdf --icp
expect_text "the ICP refusal says what to do" "set fusion: voxel"
expect_exit 2 "estimated poses need colour images" -- "$bin" map "$work/ds" --out "$work/c9.pcd" --poses estimated
expect_text "the refusal names the frame and what to do" "depth frame 0 (depth/0.000000.png) has no colour image"
[ -e "$work/c9.pcd" ] && fail "refused map left a cloud" || pass "refused map left nothing"
expect_exit 0 "dataset with colour" -- "$bin" dataset exp1 --out "$work/dsrgb" --frames 3 --rgb
expect_exit 0 "map with estimated poses" -- "$bin" map "$work/dsrgb" --out "$work/c9.pcd" --poses estimated
expect_text "map reports the RGB-D odometry" "RGB-D odometry: "
expect_text "map names the estimated poses" "poses estimated: ATE RMSE"
expect_exit 0 "map of a dataset without masks" -- "$bin" map "$work/ds3" --out "$work/c8.pcd"
expect_text "map warns that the robot's pixels stay" "3 of 3 frames have no mask, and meta.json says the robot is in the scene"
expect_exit 0 "map of it keeping the robot" -- "$bin" map "$work/ds3" --out "$work/c8.pcd" --keep-robot
grep -qF "have no mask" "$work/out.txt" && fail "--keep-robot still warned" || pass "--keep-robot asked for the robot: no warning"
expect_exit 2 "map --out must be .pcd or .ply" -- "$bin" map "$work/ds" --out "$work/c.txt"
expect_text "map --out explained" "ending in .pcd or .ply"
expect_exit 2 "map of a missing folder" -- "$bin" map "$work/nope" --out "$work/c4.pcd"
mkdir -p "$work/nogt" && cp -r "$work/ds/." "$work/nogt/" && rm "$work/nogt/groundtruth.txt"
expect_exit 2 "map needs poses" -- "$bin" map "$work/nogt" --out "$work/c5.pcd"
expect_text "map names the frame without a pose" "depth frame 0"
[ -e "$work/c5.pcd" ] && fail "failed map left a cloud" || pass "failed map left nothing"

# model: initial + TEM on a cloud, with the error report and figures
expect_exit 0 "model the map" -- "$bin" model "$work/run/cloud.pcd" --truth "$work/run/truss.json" --out "$work/model"
for f in initial.json members.json report.json metrics.csv figures/length.png figures/axis_angle.png; do
  [ -s "$work/model/$f" ] && pass "model writes $f" || fail "model wrote no $f"
done
expect_text "model summary has TEM" "TEM      length error"
grep -q '"mean_relative_length_error"' "$work/model/report.json" && pass "report has the metrics" \
  || fail "report lacks the metrics"
expect_exit 0 "model without truth" -- "$bin" model "$work/c.pcd" --out "$work/model2"
grep -q '"evaluation_skipped"' "$work/model2/report.json" && pass "no truth: evaluation skipped with a reason" \
  || fail "report lacks evaluation_skipped"
# bad clouds and configs
head -c 300 "$work/run/cloud.pcd" > "$work/cut.pcd"
expect_exit 2 "truncated PCD" -- "$bin" model "$work/cut.pcd" --out "$work/m3"
expect_text "truncated PCD explained" "truncated"
[ -e "$work/m3" ] && fail "truncated PCD left output" || pass "truncated PCD left nothing"
printf 'VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\nnan nan nan\n1 2 3\n' > "$work/nan.pcd"
expect_exit 0 "NaN cloud gives an empty model" -- "$bin" model "$work/nan.pcd" --out "$work/m4"
expect_text "NaN points are counted" "1 NaN/inf points dropped"
expect_text "empty model says why" "empty model:"
grep -q "not finite" "$work/out.txt" && fail "half NaN is not most: no warning expected" \
  || pass "half NaN: no warning"
printf 'VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 4\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA ascii\nnan nan nan\n1 2 3\nnan 0 0\n0 0 nan\n' > "$work/nan3.pcd"
expect_exit 0 "mostly NaN cloud" -- "$bin" model "$work/nan3.pcd" --out "$work/m4b"
expect_text "mostly NaN cloud warns with the count" "warning $work/nan3.pcd: 3 of 4 points are not finite and were dropped"
# the same cloud against a truth: nothing is visible and nothing modelled,
# so recall, precision and the errors have no value (they read 100%, 100%
# and 0.0 mm before), in the summary and in report.json
expect_exit 0 "empty model against a truth" -- "$bin" model "$work/nan.pcd" --truth "$work/run/truss.json" --out "$work/m4t"
expect_text "no recall, with the reason" "recall — (no true member is visible in the cloud"
expect_text "no precision, with the reason" "precision — (the model has no members)"
python3 - "$work/m4t/report.json" <<'PY' && pass "report.json: null metrics with reasons" || fail "report.json of an empty model"
import json, sys
e = json.load(open(sys.argv[1]))["evaluation"]["tem"]
for k in ("recall", "precision", "mean_length_error", "max_axis_offset"):
    assert e[k] is None and e["null_reasons"][k], k
PY
expect_exit 2 "model of a missing cloud" -- "$bin" model "$work/none.pcd" --out "$work/m5"
expect_text "missing cloud named" "none.pcd: no such file"
printf 'tem:\n  lambda: 2.5\n  epsilom: 0.5\n' > "$work/tem.yaml"
expect_exit 2 "unknown config key" -- "$bin" model "$work/c.pcd" --out "$work/m6" --config "$work/tem.yaml"
expect_text "unknown config key named with its line" "tem.yaml:3:3: tem.epsilom: unknown key"
printf 'tem:\n  lambda: 0.5\n' > "$work/tem2.yaml"
expect_exit 2 "lambda out of range" -- "$bin" model "$work/c.pcd" --out "$work/m7" --config "$work/tem2.yaml"
expect_text "lambda range explained" "tem.lambda: 0.5 is not allowed"
[ -e "$work/m7" ] && fail "bad config left output" || pass "bad config left nothing"

# bad scenarios: message names file:line and key, exit 2, nothing written
bad() {  # bad NAME EXPECTED_TEXT <<< yaml
  local name="$1" text="$2"
  cat > "$work/$name.yaml"
  for sub in scene dataset run; do
    expect_exit 2 "bad scenario: $name ($sub)" -- "$bin" $sub "$work/$name.yaml" --out "$work/out-$name"
    expect_text "bad scenario $name names the place ($sub)" "$text"
    if [ -e "$work/out-$name" ] || ls -a "$work" | grep -q "out-$name.partial"; then
      fail "bad scenario $name left output behind ($sub)"
    else pass "bad scenario $name left nothing ($sub)"; fi
  done
}
bad syntax "syntax.yaml:4:6: YAML syntax error" <<'Y'
truss:
  members:
    - {id: m0, a: [0, 0, 0.1], b: [0, 0, 1.5], radius: 0.02
robot:
Y
bad unknown_key "unknown_key.yaml:6:" <<'Y'
truss:
  members:
    - {id: m0, a: [0, 0, 0.1], b: [0, 0, 1.5], radius: 0.02}
robot:
  start: {member: m0}
colour: red
goal: {point: [0, 0, 1]}
Y
bad zero_length "zero_length.yaml:3:" <<'Y'
truss:
  members:
    - {id: m0, a: [0, 0, 1.0], b: [0, 0, 1.0], radius: 0.02}
robot:
  start: {member: m0}
goal: {point: [0, 0, 1]}
Y
bad negative_radius "radius" <<'Y'
truss:
  members:
    - {id: m0, a: [0, 0, 0.1], b: [0, 0, 1.5], radius: -0.02}
robot:
  start: {member: m0}
goal: {point: [0, 0, 1]}
Y
bad missing_start "missing_start.yaml:5:" <<'Y'
truss:
  members:
    - {id: m0, a: [0, 0, 0.1], b: [0, 0, 1.5], radius: 0.02}
robot:
  start: {member: m7}
goal: {point: [0, 0, 1]}
Y
bad nan_goal "nan_goal.yaml:6:" <<'Y'
truss:
  members:
    - {id: m0, a: [0, 0, 0.1], b: [0, 0, 1.5], radius: 0.02}
robot:
  start: {member: m0}
goal: {point: [0, .nan, 1]}
Y
expect_exit 2 "missing scenario file" -- "$bin" scene "$work/none.yaml" --out "$work/none"
expect_text "missing scenario is named" "none.yaml"

if [ "$failures" -ne 0 ]; then echo "$failures CLI check(s) failed" >&2; exit 1; fi
echo "all CLI checks passed"
