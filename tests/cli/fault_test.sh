#!/usr/bin/env bash
# Faults the machine makes, on the real binary: a full disk (a small tmpfs)
# while writing a dataset, a model and eval results; a read-only output
# folder; corrupt and truncated eval results; SIGKILL at random moments of
# an eval, 20 times. Each must end in a clear error (or a completed sweep
# after --resume) with nothing half-written left behind.
#   fault_test.sh path/to/climbsim
# The tmpfs parts need a mount namespace (root, or unprivileged user
# namespaces); without one they are skipped and say so.
set -uo pipefail
bin="$(realpath "$1")"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

# the runs of the eval parts: the true ladder needs no scan (~1 s each)
sweep=(ladder --seeds 0..3 --models truth --jobs 2)
runs=4

# in_tmpfs SIZE SCRIPT: runs bash SCRIPT in a private mount namespace with a
# tmpfs of SIZE mounted at $work/mnt (gone when it exits, whatever happens)
mkdir -p "$work/mnt"
can_mount=0
if unshare -m bash -c "mount -t tmpfs -o size=64k tmpfs '$work/mnt'" 2> /dev/null; then
  can_mount=1
elif unshare -rm bash -c "mount -t tmpfs -o size=64k tmpfs '$work/mnt'" 2> /dev/null; then
  can_mount=2
fi
in_tmpfs() {
  local size="$1" script="$2" flags=-m
  [ "$can_mount" = 2 ] && flags=-rm
  unshare $flags bash -c "mount -t tmpfs -o size=$size tmpfs '$work/mnt' || exit 1
    bin='$bin'; work='$work'; mnt='$work/mnt'; runs=$runs
    source '$(dirname "${BASH_SOURCE[0]}")/lib.sh'
    $script"
}

# leftovers DIR: the names of partial or temporary files under a folder
leftovers() { find "$1" \( -name '*partial*' -o -name '*.tmp*' -o -name '.*.tmp-*' \) -print; }

# check_sweep DIR LABEL: every run of the sweep has exactly one valid result,
# and nothing else is in runs/ or work/
check_sweep() {
  local dir="$1" label="$2"
  python3 - "$dir" "$runs" <<'PY' && pass "$label: each run has exactly one result" || fail "$label: results wrong"
import json, os, sys
d, n = sys.argv[1], int(sys.argv[2])
files = sorted(os.listdir(os.path.join(d, "runs")))
ids = [json.load(open(os.path.join(d, "runs", f)))["run_id"] for f in files]
assert len(files) == n, files
assert sorted(f[:-5] for f in files) == sorted(ids) and len(set(ids)) == n, (files, ids)
for f in files:
    r = json.load(open(os.path.join(d, "runs", f)))
    assert r["outcome"] in ("success", "failure"), (f, r["outcome"], r.get("failure_reason"))
work = os.path.join(d, "work")
assert not os.path.exists(work) or os.listdir(work) == [], os.listdir(work)
PY
  local left; left=$(leftovers "$dir")
  [ -z "$left" ] && pass "$label: no partial or temporary files" || fail "$label: left behind: $left"
}

export -f leftovers check_sweep
if [ "$can_mount" = 0 ]; then
  echo "skip: the disk-full and read-only parts need a mount namespace (root or user namespaces)"
else
  # (an output the machine cannot take is the user's to fix, like bad input:
# exit 2 with the path and the system's reason)
# --- a full disk while writing a dataset: 10 frames of depth, colour and
  # masks do not fit in 1 MB
  in_tmpfs 1m '
    expect_exit 2 "dataset on a full disk" -- "$bin" dataset exp1 --frames 10 --out "$mnt/ds"
    expect_text "the dataset error says the disk is full" "No space left on device"
    [ -z "$(ls -A "$mnt")" ] && pass "dataset: nothing half-written" || fail "dataset left: $(ls -A "$mnt")"
    exit $failures' || failures=$((failures + 1))

  # --- a full disk while writing a model: a cloud of two known cylinders,
  # a disk with a few kB free
  python3 - "$work/two.pcd" <<'PY'
import math, random, sys
random.seed(1)
pts = []
for x0 in (0.0, 0.6):
    for _ in range(6000):
        t = random.uniform(0, 2 * math.pi)
        pts.append((x0 + 0.025 * math.cos(t), 0.025 * math.sin(t), random.uniform(0.2, 1.8)))
with open(sys.argv[1], "w") as f:
    f.write("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n")
    f.write(f"WIDTH {len(pts)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(pts)}\nDATA ascii\n")
    f.writelines(f"{x:.5f} {y:.5f} {z:.5f}\n" for x, y, z in pts)
PY
  expect_exit 0 "model of two cylinders (disk not full)" -- "$bin" model "$work/two.pcd" --out "$work/model_ok"
  in_tmpfs 256k '
    head -c $((252 * 1024)) /dev/zero > "$mnt/filler" 2> /dev/null
    expect_exit 2 "model on a full disk" -- "$bin" model "$work/two.pcd" --out "$mnt/model"
    expect_text "the model error says the disk is full" "No space left on device"
    [ "$(ls -A "$mnt")" = filler ] && pass "model: nothing half-written" || fail "model left: $(ls -A "$mnt")"
    exit $failures' || failures=$((failures + 1))

  # --- a full disk during an eval, then --resume once there is room
  in_tmpfs 4m '
    head -c $((4056 * 1024)) /dev/zero > "$mnt/filler"
    "$bin" eval '"${sweep[*]}"' --out "$mnt/ev" > "$work/out.txt" 2>&1
    code=$?
    [ "$code" -eq 2 ] && pass "eval on a full disk fails (exit 2)" || fail "eval on a full disk exited $code, expected 2"
    expect_text "the eval error says the disk is full" "No space left on device"
    rm "$mnt/filler"
    expect_exit 0 "eval --resume completes the sweep" -- "$bin" eval '"${sweep[*]}"' --out "$mnt/ev" --resume
    check_sweep "$mnt/ev" "disk full, then resumed"
    exit $failures' || failures=$((failures + 1))

  # --- a read-only output folder
  in_tmpfs 1m '
    mount -o remount,ro "$mnt"
    expect_exit 2 "run into a read-only folder" -- "$bin" run ladder --model truth --out "$mnt/run"
    expect_text "the error names the folder" "$mnt/run"
    expect_text "the error says it is read-only" "Read-only file system"
    expect_exit 2 "eval into a read-only folder" -- "$bin" eval '"${sweep[*]}"' --out "$mnt/ev"
    expect_text "the eval error says it is read-only" "Read-only file system"
    exit $failures' || failures=$((failures + 1))
fi

# --- SIGKILL at random moments of an eval, 20 times, then --resume
ev="$work/ev"
RANDOM=16  # the kill times are the same on every run of the test
for i in $(seq 1 20); do
  "$bin" eval "${sweep[@]}" --out "$ev" --resume > "$work/kill.log" 2>&1 &
  pid=$!
  sleep "$(printf '0.%03d' $((RANDOM % 1000)))"
  sleep $((RANDOM % 3))
  kill -KILL "$pid" 2> /dev/null
  wait "$pid" 2> /dev/null
done
# the runs die with eval (PR_SET_PDEATHSIG): none is left running
sleep 0.5
stray=$(pgrep -f -- "--out $ev/work" || true)
[ -z "$stray" ] && pass "no run outlives a killed eval" || fail "stray runs: $stray"
expect_exit 0 "eval --resume after 20 kills" -- "$bin" eval "${sweep[@]}" --out "$ev" --resume
check_sweep "$ev" "killed 20 times, then resumed"
echo "kills: 20; results after resume: $(ls "$ev/runs" | wc -l) of $runs"

# --- a corrupt and a truncated result: report names both and aggregates
# the rest; --resume reruns exactly those two
first=$(ls "$ev/runs" | sed -n 1p)
second=$(ls "$ev/runs" | sed -n 2p)
echo '{"schema_version": 1, "outcome": ' > "$ev/runs/$first"
head -c 200 "$ev/runs/$second" > "$work/cut" && mv "$work/cut" "$ev/runs/$second"
expect_exit 0 "report with a corrupt and a truncated result" -- "$bin" report "$ev"
expect_text "report names the corrupt result" "$first"
expect_text "report names the truncated result" "$second"
python3 - "$ev/summary.json" "$runs" <<'PY' && pass "report aggregates the other runs" || fail "report summary wrong"
import json, sys
s = json.load(open(sys.argv[1]))
n = sum(m["runs"] for m in s["models"].values()) if isinstance(s["models"], dict) else sum(m["runs"] for m in s["models"])
assert n == int(sys.argv[2]) - 2, (n, s)
PY
expect_exit 0 "eval --resume reruns the two" -- "$bin" eval "${sweep[@]}" --out "$ev" --resume
expect_text "resume names what it reruns" "rerunning"
grep -c "success\|failure" "$work/out.txt" > /dev/null
check_sweep "$ev" "corrupt results rerun"

echo "fault tests: $failures failure(s)"
[ "$failures" -eq 0 ]
