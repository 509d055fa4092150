"""Scans and datasets from Python against the CLI's."""

import re
import shutil
import time

import numpy as np
import pytest

import climbsim
from conftest import files_of

FRAMES = 3  # exp1's first frames: enough to see the truss and the robot


@pytest.fixture(scope="module")
def datasets(tmp_path_factory, cli):
    """exp1's first frames with colour, seed 5, from Python and the CLI."""
    root = tmp_path_factory.mktemp("datasets")
    calls = []
    record = climbsim.write_dataset(
        "exp1", str(root / "python"), seed=5, frames=FRAMES, rgb=True,
        progress=lambda *a: calls.append(a))
    cli("dataset", "exp1", "--seed", 5, "--frames", FRAMES, "--rgb", "--out",
        root / "cli")
    return root, record, calls


def test_a_dataset_from_python_is_the_clis_byte_for_byte(datasets):
    root, record, _ = datasets
    python, cli = files_of(root / "python"), files_of(root / "cli")
    assert sorted(python) == sorted(cli)
    # depth, mask and rgb PNGs; depth.txt, mask.txt, rgb.txt,
    # groundtruth.txt, intrinsics.json, truss.json, meta.json and the
    # marker of a climbsim output folder
    assert len(python) == 3 * FRAMES + 8
    for name in python:
        assert python[name] == cli[name], name
    assert record["frames"] == FRAMES and record["bytes"] > 0


def test_writing_a_dataset_reports_progress_per_frame(datasets):
    _, _, calls = datasets
    assert calls == [("dataset", i, FRAMES) for i in range(1, FRAMES + 1)]


def test_scanned_frames_are_the_datasets_frames(datasets):
    root, _, _ = datasets
    written = climbsim.read_dataset(str(root / "python"))
    assert len(written) == FRAMES
    scan = climbsim.scan("exp1", seed=5, frames=FRAMES, rgb=True)
    assert len(scan) == FRAMES
    frames = list(scan)
    assert [f.index for f in frames] == list(range(FRAMES))
    for f in frames:
        d = written[f.index]
        assert f.depth.dtype == np.float32 and f.depth.shape == (424, 512)
        # the PNG holds round(z · 5000): the same integers, exactly
        np.testing.assert_array_equal(np.rint(f.depth.astype(float) * 5000),
                                      np.rint(d.depth.astype(float) * 5000))
        np.testing.assert_array_equal(f.mask, d.mask)
        np.testing.assert_array_equal(f.rgb, d.rgb)
        # groundtruth.txt holds 9 decimals of metres and of the quaternion
        np.testing.assert_allclose(f.X_WO, d.X_WO, atol=1e-8)
        assert f.timestamp == pytest.approx(d.timestamp, abs=1e-6)
        # some pixels see the robot (mask 30000+), some the truss (1..9999)
        assert (f.mask >= 30000).any() and ((f.mask > 0) & (f.mask < 10000)).any()
    np.testing.assert_allclose(frames[0].X_WO[:3, :3].T @ frames[0].X_WO[:3, :3],
                               np.eye(3), atol=1e-12)
    assert written.truth.to_json() == climbsim.load_scenario("exp1").truss.to_json()


def test_a_scan_closed_early_stops():
    scan = climbsim.scan("exp1", frames=10, noise="none", masks=False)
    first = next(scan)
    assert first.index == 0 and first.mask is None and first.rgb is None
    time.sleep(1.0)  # the scan renders two frames ahead meanwhile
    scan.close()  # and drops them
    with pytest.raises(StopIteration):
        next(scan)


def test_bad_scan_options_are_named():
    with pytest.raises(climbsim.UsageError, match="frames 0: expected 1..100000"):
        climbsim.scan("exp1", frames=0)
    with pytest.raises(climbsim.UsageError, match="noise 'loud'"):
        climbsim.scan("exp1", noise="loud")


def test_a_progress_callback_that_raises_stops_the_dataset(tmp_path):
    class Stop(Exception):
        pass

    def stop(stage, done, total):
        raise Stop(f"stopped at {done}")

    out = tmp_path / "stopped"
    with pytest.raises(Stop, match="stopped at 1"):
        climbsim.write_dataset("exp1", str(out), frames=3, progress=stop)
    # nothing half-written: neither the folder nor its staging sibling
    assert list(tmp_path.iterdir()) == []


def test_mapping_from_python_is_the_clis(datasets, cli, tmp_path):
    root, _, _ = datasets
    m = climbsim.map_dataset(str(root / "python"))
    cli("map", root / "cli", "--out", tmp_path / "cloud.pcd")
    from_cli = climbsim.read_cloud(str(tmp_path / "cloud.pcd"))
    assert m.cloud.dtype == np.float32 and m.cloud.shape[1] == 3
    np.testing.assert_array_equal(m.cloud, from_cli)
    assert m.poses.shape == (FRAMES, 4, 4)
    assert m.summary["frames"] == FRAMES and m.summary["poses"] == "truth"
    # true poses: the trajectory error is zero
    assert m.summary["ate_rmse"] == pytest.approx(0, abs=1e-9)


def test_estimated_poses_come_with_their_trajectory(datasets, cli, tmp_path):
    root, _, _ = datasets
    m = climbsim.map_dataset(str(root / "python"),
                             options={"poses": "estimated"})
    done = cli("map", root / "cli", "--poses", "estimated", "--out",
               tmp_path / "cloud.pcd")
    rows = [line.split() for line in open(tmp_path / "trajectory.txt")
            if not line.startswith("#")]
    assert len(rows) == FRAMES == len(m.poses)
    # trajectory.txt holds 9 decimals
    for row, t, pose in zip(rows, m.timestamps, m.poses):
        assert float(row[0]) == pytest.approx(t, abs=1e-9)
        np.testing.assert_allclose([float(x) for x in row[1:4]], pose[:3, 3],
                                   atol=1e-8)
    assert m.summary["poses"] == "estimated"
    assert m.summary["seconds"]["tracking"] > 0
    ate = re.search(r"ATE RMSE ([0-9.]+) mm", done.stdout).group(1)
    assert f"{m.summary['ate_rmse'] * 1e3:.2f}" == ate


def test_bad_mapping_options_are_named():
    with pytest.raises(climbsim.ScenarioError, match="mapping.pose"):
        climbsim.map_dataset(".", options={"pose": "truth"})
    with pytest.raises(climbsim.UsageError, match="not a folder"):
        climbsim.map_dataset("/no/such/dataset")


def test_a_broken_dataset_raises_the_clis_message(datasets, cli, tmp_path):
    root, _, _ = datasets
    broken = tmp_path / "broken"
    shutil.copytree(root / "python", broken)
    lines = (broken / "groundtruth.txt").read_text().splitlines()
    lines[-1] = lines[-1].rsplit(" ", 1)[0] + " x"  # a quaternion's w
    (broken / "groundtruth.txt").write_text("\n".join(lines) + "\n")
    with pytest.raises(climbsim.DatasetError) as caught:
        climbsim.map_dataset(str(broken))
    done = cli("map", broken, "--out", tmp_path / "cloud.pcd", check=False)
    assert done.returncode == 2
    assert done.stderr.strip() == f"error: {caught.value}"
    assert f"groundtruth.txt:{len(lines)}" in str(caught.value)
