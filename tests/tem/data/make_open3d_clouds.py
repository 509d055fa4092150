#!/usr/bin/python3
"""Writes the cloud fixtures of tests/tem/cloud_io_test.cc.

One known cloud of 200 points, written by Open3D's own writers and by PCL's
command-line converters in every encoding and in both precisions, so that
the test can check that tem::ReadCloud reads what real tools write (Open3D's
default write_point_cloud writes PLY with `property double x`, which PCL's
typed PointXYZ reader used to read as all zeros).

Needs python3-open3d (Debian: `apt-get install python3-open3d`; run it with
Debian's /usr/bin/python3, where that package installs) and pcl-tools
(`apt-get install pcl-tools`). Neither is part of the build and CI does not
run this script: the files it writes are committed. Run it from anywhere:

    /usr/bin/python3 tests/tem/data/make_open3d_clouds.py

The coordinates are whole millimetres (k / 1000 m for integers k, |k| <
100000), so every writer prints them exactly even in ASCII (Open3D's ASCII
PLY keeps 6 significant digits), and few of them are exact as float (only
multiples of 1/8 m are), so a reader that mixes up float and double gives
wrong numbers. The test computes the same coordinates in C++ (KnownPoint).
"""

import pathlib
import subprocess
import tempfile

import numpy as np
import open3d as o3d

NUM_POINTS = 200
HERE = pathlib.Path(__file__).resolve().parent / "clouds"


def known_points():
    """The cloud, metres: point i in millimetres is
    (37 i - 4001, (13 i^2 mod 20011) - 10005, 97 i + 1)."""
    i = np.arange(NUM_POINTS, dtype=np.int64)
    mm = np.stack([37 * i - 4001, (13 * i * i) % 20011 - 10005, 97 * i + 1], 1)
    return mm.astype(np.float64) / 1000.0


def write_open3d(points):
    """Open3D's writers: the legacy API (o3d.io, what users call by
    default) writes PLY as double and PCD as float; the tensor API (o3d.t.io)
    keeps the tensor's dtype, which gives the other two."""
    legacy = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    tensors = {
        dtype: o3d.t.geometry.PointCloud(
            o3d.core.Tensor(points.astype(np.dtype(dtype))))
        for dtype in ("float32", "float64")
    }
    for ascii_, name in ((True, "ascii"), (False, "binary")):
        o3d.io.write_point_cloud(
            str(HERE / f"open3d_double_{name}.ply"), legacy, write_ascii=ascii_)
        o3d.t.io.write_point_cloud(
            str(HERE / f"open3d_float_{name}.ply"), tensors["float32"],
            write_ascii=ascii_)
    for ascii_, compressed, name in ((True, False, "ascii"),
                                     (False, False, "binary"),
                                     (False, True, "binary_compressed")):
        o3d.io.write_point_cloud(
            str(HERE / f"open3d_float_{name}.pcd"), legacy,
            write_ascii=ascii_, compressed=compressed)
        o3d.t.io.write_point_cloud(
            str(HERE / f"open3d_double_{name}.pcd"), tensors["float64"],
            write_ascii=ascii_, compressed=compressed)


def write_open3d_with_attributes(points):
    """The same points with normals and colours, which the reader must
    skip: Open3D writes PLY `nx ny nz red green blue` after x y z and PCD
    `normal_x normal_y normal_z rgb`."""
    legacy = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    unit = points / np.linalg.norm(points, axis=1, keepdims=True)
    legacy.normals = o3d.utility.Vector3dVector(unit)
    legacy.colors = o3d.utility.Vector3dVector(np.abs(unit))
    o3d.io.write_point_cloud(
        str(HERE / "open3d_double_normals_colours_binary.ply"), legacy)
    o3d.io.write_point_cloud(
        str(HERE / "open3d_float_normals_colours_binary_compressed.pcd"),
        legacy, compressed=True)


def run(*args):
    """Runs a PCL tool quietly; its output is shown when it fails."""
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} failed:\n{done.stdout}"
                           f"{done.stderr}")


def write_pcl():
    """PCL's converters, from Open3D's ASCII PCD of each precision (exact:
    Open3D prints 10 significant digits there)."""
    for precision in ("float", "double"):
        source = str(HERE / f"open3d_{precision}_ascii.pcd")
        for mode, name in ((1, "binary"), (2, "binary_compressed")):
            run("pcl_convert_pcd_ascii_binary", source,
                str(HERE / f"pcl_{precision}_{name}.pcd"), str(mode))
        run("pcl_pcd2ply", "-format", "0", source,
            str(HERE / f"pcl_{precision}_ascii.ply"))
        little = str(HERE / f"pcl_{precision}_binary_little_endian.ply")
        run("pcl_pcd2ply", "-format", "1", source, little)
        big = HERE / f"pcl_{precision}_binary_big_endian.ply"
        # pcl_ply2ply exits with its converter's bool (1 on success): check
        # the file it wrote instead
        subprocess.run(("pcl_ply2ply", "--format=binary_big_endian", little,
                        str(big)), check=False, capture_output=True)
        if b"format binary_big_endian" not in big.read_bytes()[:64]:
            raise RuntimeError(f"pcl_ply2ply did not write {big}")


def main():
    HERE.mkdir(exist_ok=True)
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    write_open3d(known_points())
    write_open3d_with_attributes(known_points())
    write_pcl()
    for path in sorted(HERE.iterdir()):
        print(f"{path.stat().st_size:6d}  {path.name}")


if __name__ == "__main__":
    main()
