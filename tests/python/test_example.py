"""The example script runs on a few frames and says what it found."""

import importlib.util
import os

import pytest

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "..", "scenarios",
                       "python", "example.py")


def load_example():
    spec = importlib.util.spec_from_file_location("example", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_example_maps_and_models_a_small_dataset(tmp_path, capsys):
    example = load_example()
    assert example.main(["--frames", "4", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "exp1: 4 frames of 512x424" in out
    assert len(os.listdir(tmp_path / "dataset" / "depth")) == 4
    # exp1's first four frames see its five members
    assert "  m0: length" in out and "  m4: length" in out
    assert "recall " in out and "%" in out
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "matplotlib is not installed" in out
    else:
        assert (tmp_path / "example.png").stat().st_size > 10000


def test_the_example_refuses_a_bad_frame_count(tmp_path):
    example = load_example()
    import climbsim
    with pytest.raises(climbsim.UsageError, match="frames 0"):
        example.main(["--frames", "0", "--out", str(tmp_path)])
