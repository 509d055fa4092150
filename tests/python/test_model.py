"""Truss modelling of numpy clouds against the CLI's."""

import json
import threading
import time

import numpy as np
import pytest

import climbsim

# Two members of known geometry: a 1.2 m bar along x and a 1.2 m pole.
TRUTH = {
    "members": [
        {"id": "t0", "a": [0.0, 0.0, 0.5], "b": [1.2, 0.0, 0.5],
         "radius": 0.025},
        {"id": "t1", "a": [2.0, 0.0, 0.5], "b": [2.0, 0.0, 1.7],
         "radius": 0.03},
    ],
    "linkers": [],
}


def surface_points(a, b, radius, rng, step=0.003, around=24, sigma=0.0005):
    """Points on a cylinder's surface every `step` m along its axis and at
    `around` angles, with Gaussian noise of `sigma` m."""
    a, b = np.asarray(a), np.asarray(b)
    axis = (b - a) / np.linalg.norm(b - a)
    u = np.cross(axis, [0, 0, 1] if abs(axis[2]) < 0.9 else [1, 0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    s = np.arange(0, np.linalg.norm(b - a) + 1e-9, step)
    t = np.linspace(0, 2 * np.pi, around, endpoint=False)
    S, T = np.meshgrid(s, t)
    p = (a + S.reshape(-1, 1) * axis
         + radius * (np.cos(T).reshape(-1, 1) * u
                     + np.sin(T).reshape(-1, 1) * v))
    return p + rng.normal(0, sigma, p.shape)


@pytest.fixture(scope="module")
def cloud():
    rng = np.random.default_rng(11)
    return np.vstack([surface_points(m["a"], m["b"], m["radius"], rng)
                      for m in TRUTH["members"]])


def test_a_numpy_cloud_of_known_members_is_modelled(cloud):
    stages = []
    m = climbsim.model(cloud, truth=TRUTH, progress=lambda *a: stages.append(a))
    assert stages == [("initial", 0, 0), ("tem", 0, 0), ("evaluation", 0, 0)]
    assert len(m.members) == 2
    tem = m.evaluation["tem"]
    assert tem["recall"] == 1.0 and tem["precision"] == 1.0
    by_length = sorted(m.members.members, key=lambda x: x.direction[2])
    bar, pole = by_length
    # an end is found at the last projected point before the gap: within
    # one 3 mm step of the true end plus the noise's 3σ (1.5 mm)
    for member, true in ((bar, TRUTH["members"][0]),
                         (pole, TRUTH["members"][1])):
        ends = sorted([tuple(member.a), tuple(member.b)])
        true_ends = sorted([tuple(true["a"]), tuple(true["b"])])
        np.testing.assert_allclose(ends, true_ends, atol=0.0045)
        # the radius fitted to ~10k points of 0.5 mm noise: within 0.5 mm
        assert member.radius == pytest.approx(true["radius"], abs=0.0005)


def test_the_model_is_the_clis_on_the_same_cloud(cloud, cli, tmp_path):
    pcd = tmp_path / "cloud.pcd"
    climbsim.write_cloud(cloud, str(pcd))
    truth = tmp_path / "truss.json"
    truth.write_text(json.dumps(TRUTH))
    cli("model", pcd, "--truth", truth, "--out", tmp_path / "cli")
    m = climbsim.model(climbsim.read_cloud(str(pcd)), truth=str(truth))
    cli_dir = tmp_path / "cli"
    assert m.members.to_json() == (cli_dir / "members.json").read_text()
    assert m.initial.to_json() == (cli_dir / "initial.json").read_text()
    report = json.loads((cli_dir / "report.json").read_text())
    ours = m.report
    for key in ("evaluation", "initial", "parameters", "points"):
        assert ours[key] == report[key], key
    assert ours["tem"]["merged_from"] == report["tem"]["merged_from"]
    # written from Python, the model's files are the CLI's but for timings
    written = tmp_path / "python"
    m.write(str(written))
    assert sorted(p.name for p in written.iterdir()) == sorted(
        p.name for p in cli_dir.iterdir())
    assert (written / "metrics.csv").read_text() == (
        cli_dir / "metrics.csv").read_text()


def test_a_cloud_of_the_wrong_shape_is_a_value_error():
    with pytest.raises(ValueError, match=r"cloud: expected an N×3 array.*\(5, 2\)"):
        climbsim.model(np.zeros((5, 2)))
    with pytest.raises(ValueError, match="cloud: expected an N×3"):
        climbsim.model("cloud.pcd")


def test_a_nan_point_is_a_value_error_naming_its_row():
    points = np.zeros((4, 3))
    points[2, 1] = np.nan
    with pytest.raises(ValueError, match="cloud: row 2 is"):
        climbsim.model(points)


def test_a_bad_config_key_is_named(cloud):
    with pytest.raises(climbsim.ScenarioError, match="tem.lambda_"):
        climbsim.model(cloud[:100], config={"tem": {"lambda_": 2}})


def test_an_empty_cloud_is_a_model_without_members():
    m = climbsim.model(np.zeros((0, 3)), truth=TRUTH)
    assert len(m.members) == 0
    # nothing to measure is null with a reason, never 100%
    assert m.evaluation["tem"]["precision"] is None


def test_modelling_lets_other_python_threads_run(cloud):
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.001)

    thread = threading.Thread(target=tick)
    thread.start()
    start = time.monotonic()
    climbsim.model(cloud)
    end = time.monotonic()
    stop.set()
    thread.join()
    # the call takes ~70 ms, in which the ticker runs dozens of times;
    # holding the GIL, the call would let it run at most once (at the
    # interpreter's 5 ms switch interval)
    assert end - start > 0.05
    assert sum(start < t < end for t in ticks) >= 5
