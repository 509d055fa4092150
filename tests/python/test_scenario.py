"""Scenarios and trusses from Python: loading, seeds, errors."""

import json
import math

import numpy as np
import pytest

import climbsim

# Two members between three linkers: m0 along x, m1 up from its end.
TWO_MEMBERS = {
    "name": "two",
    "seed": 3,
    "truss": {
        "linkers": [
            {"id": "A", "position": [0.0, 0.0, 0.5]},
            {"id": "B", "position": [1.2, 0.0, 0.5]},
            {"id": "C", "position": [1.2, 0.0, 1.7]},
        ],
        "members": [
            {"id": "m0", "a": "A", "b": "B", "radius": 0.025},
            {"id": "m1", "a": "B", "b": "C", "radius": 0.03},
        ],
    },
    "robot": {"start": {"member": "m0", "s": 0.6, "angle": 1.5708}},
    "goal": {"member": "m1", "s": 0.9},
}


def test_a_dict_loads_with_its_geometry():
    sc = climbsim.load_scenario(TWO_MEMBERS)
    assert sc.name == "two" and sc.seed == 3
    members = {m.id: m for m in sc.truss.members}
    assert sorted(members) == ["m0", "m1"]
    # members end on the linkers' faces or centres: the axis stays the line
    # between the two linker centres, so its direction is exact
    np.testing.assert_allclose(members["m0"].direction, [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(members["m1"].direction, [0, 0, 1], atol=1e-12)
    assert members["m1"].radius == 0.03
    assert 1.0 < members["m0"].length <= 1.2
    assert sc.start["member"] == "m0" and sc.start["gripper"] == 1
    # the goal is m1 at s = 0.9 from its end a
    expected = members["m1"].a + 0.9 * members["m1"].direction
    np.testing.assert_allclose(sc.goal, expected, atol=1e-9)


def test_the_truss_dict_is_truss_json():
    truss = climbsim.load_scenario(TWO_MEMBERS).truss
    d = truss.to_dict()
    assert d == json.loads(truss.to_json())
    again = climbsim.Truss.from_dict(d)
    assert again.to_json() == truss.to_json()
    assert [m["id"] for m in d["members"]] == ["m0", "m1"]


def test_a_shipped_name_loads_the_shipped_file():
    sc = climbsim.load_scenario("exp1")
    assert sc.name == "exp1" and sc.source.endswith("scenarios/exp1.yaml")
    assert [m.id for m in sc.truss.members] == ["m0", "m1", "m2", "m3", "m4"]
    K = sc.intrinsics
    assert (K.width, K.height) == (512, 424)
    # fx from the 60° vertical field of view: (424 / 2) / tan(30°)
    assert K.fy == pytest.approx(212 / math.tan(1.0472 / 2), rel=1e-9)
    assert K.matrix.shape == (3, 3)


def test_the_seed_makes_the_generated_truss():
    random = {"truss": {"generator": {"type": "random", "members": 8}},
              "robot": {"start": {"member": "m0"}}}
    a = climbsim.load_scenario(random, seed=4).truss.to_json()
    b = climbsim.load_scenario(random, seed=5).truss.to_json()
    assert a != b
    assert climbsim.load_scenario(random, seed=4).truss.to_json() == a
    # a loaded scenario takes a new seed as its source would
    sc = climbsim.load_scenario(random, seed=5)
    assert climbsim.load_scenario(sc, seed=4).truss.to_json() == a


def test_a_bad_scenario_raises_the_clis_message(tmp_path, cli):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\ntruss:\n  members: []\n  colour: red\n")
    with pytest.raises(climbsim.ScenarioError) as caught:
        climbsim.load_scenario(str(bad))
    done = cli("dataset", bad, "--out", tmp_path / "out", check=False)
    assert done.returncode == 2
    assert done.stderr.strip() == f"error: {caught.value}"
    assert "truss.colour" in str(caught.value)
    # a ScenarioError is a ValueError, for code that catches those
    assert isinstance(caught.value, ValueError)


def test_unknown_keys_of_a_dict_are_named():
    bad = dict(TWO_MEMBERS, robots={})
    with pytest.raises(climbsim.ScenarioError, match="robots"):
        climbsim.load_scenario(bad)


def test_bad_arguments_are_value_errors_naming_them():
    with pytest.raises(climbsim.UsageError, match="not found"):
        climbsim.load_scenario("no_such_scenario")
    with pytest.raises(ValueError, match="scenario: expected a path"):
        climbsim.load_scenario(42)
    with pytest.raises(ValueError, match="seed -1"):
        climbsim.load_scenario("exp1", seed=-1)
    with pytest.raises(ValueError, match="scenario: cannot be written as JSON"):
        climbsim.load_scenario({"seed": float("nan")})
