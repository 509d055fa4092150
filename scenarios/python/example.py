#!/usr/bin/env python3
"""climbsim from Python: a small depth dataset, mapped, modelled, shown.

    ./climb python scenarios/python/example.py [--scenario exp1] [--frames 8]
        [--out out/example]

Writes a TUM RGB-D dataset of the scenario's first frames, fuses it into a
cloud, models the cloud (initial modelling and TEM) against the true truss
and prints the members. With matplotlib (Debian: python3-matplotlib) it also
saves DIR/example.png: three depth frames, and the modelled members over the
true ones seen from the front (x-z).
"""

import argparse
import os
import sys

import numpy as np

import climbsim


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="exp1",
                   help="scenario file or shipped scenario name (exp1)")
    p.add_argument("--frames", type=int, default=8,
                   help="frames of the sensor trajectory to scan (8)")
    p.add_argument("--seed", type=int, default=None,
                   help="the scenario's seed (default: its own)")
    p.add_argument("--out", default="out/example", help="output folder")
    return p.parse_args(argv)


def progress(stage, done, total):
    print(f"\r{stage}: {done}/{total}", end="\n" if done == total else "",
          file=sys.stderr, flush=True)


def show(dataset, truth, model, path):
    """Depth frames and the members seen from the front, into `path`."""
    import matplotlib
    matplotlib.use("Agg")  # headless: write a file, open no window
    import matplotlib.pyplot as plt

    picks = np.linspace(0, len(dataset) - 1, 3).round().astype(int)
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.6))
    for ax, i in zip(axes, picks):
        depth = np.where(dataset[i].depth > 0, dataset[i].depth, np.nan)
        im = ax.imshow(depth, cmap="viridis")
        ax.set_title(f"frame {i}: depth (m)")
        ax.axis("off")
        fig.colorbar(im, ax=ax, fraction=0.04)
    ax = axes[3]
    for m in truth.members:
        ax.plot([m.a[0], m.b[0]], [m.a[2], m.b[2]], color="0.7", lw=6)
    for m in model.members.members:
        ax.plot([m.a[0], m.b[0]], [m.a[2], m.b[2]], color="tab:red", lw=1.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_title("true (grey) and modelled (red) members")
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def main(argv):
    args = parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    scenario = climbsim.load_scenario(args.scenario, seed=args.seed)
    data_dir = os.path.join(args.out, "dataset")
    climbsim.write_dataset(scenario, data_dir, frames=args.frames,
                           progress=progress)
    dataset = climbsim.read_dataset(data_dir)
    mapped = climbsim.map_dataset(data_dir, progress=progress)
    print(f"{scenario.name}: {len(dataset)} frames of "
          f"{dataset.intrinsics.width}x{dataset.intrinsics.height}, "
          f"{len(mapped.cloud)} points after mapping")
    model = climbsim.model(mapped.cloud, truth=scenario.truss)
    for m in model.members.members:
        print(f"  {m.id}: length {m.length:.3f} m, radius {m.radius * 1e3:.1f} "
              f"mm, from {np.round(m.a, 3)} to {np.round(m.b, 3)}")
    tem = model.evaluation["tem"]
    recall = "—" if tem["recall"] is None else f"{tem['recall']:.0%}"
    print(f"recall {recall} of the {len(scenario.truss)} true members")
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print("matplotlib is not installed (python3-matplotlib): no figure")
        return 0
    figure = os.path.join(args.out, "example.png")
    show(dataset, scenario.truss, model, figure)
    print(f"wrote {figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
