"""Reads the files protseg writes with NumPy, plyfile, binvox and meshio, and checks their contents.

Usage: cargo xtask io-samples DIR && python scripts/check_written.py DIR
"""

import json
import pathlib
import sys

import binvox
import meshio
import numpy as np
import plyfile


def main(d: pathlib.Path) -> int:
    want = json.loads((d / "expected.json").read_text())
    points = np.array(want["points"], dtype=np.float64)
    labels = np.array(want["labels"], dtype=np.int32)
    cells = np.array(want["cells"], dtype=np.int32)

    got = np.load(d / "labels.npy")
    assert got.dtype == np.int32 and np.array_equal(got, labels), "labels.npy"
    got = np.load(d / "points.npy")
    assert got.dtype == np.float64 and np.array_equal(got, points), "points.npy"
    got = np.load(d / "cells.npy")
    assert got.dtype == np.int32 and np.array_equal(got, cells), "cells.npy"

    csv = np.loadtxt(d / "points.csv", delimiter=",", skiprows=1)
    assert np.array_equal(csv[:, :3], points) and np.array_equal(csv[:, 3].astype(np.int32), labels), "points.csv"
    assert (d / "points.csv").read_text().splitlines()[0] == "x,y,z,label"

    ply = plyfile.PlyData.read(d / "labelled.ply")
    v = ply["vertex"]
    xyz = np.stack([v["x"], v["y"], v["z"]], axis=1)
    assert np.array_equal(xyz, points.astype(np.float32)), "labelled.ply coordinates"
    assert np.array_equal(v["label"], labels), "labelled.ply labels"
    palette = np.array(want["palette"], dtype=np.uint8)
    rgb = np.stack([v["red"], v["green"], v["blue"]], axis=1)
    expected_rgb = np.where(labels[:, None] >= 0, palette[np.maximum(labels, 0) % len(palette)], want["unassigned"])
    assert np.array_equal(rgb, expected_rgb), "labelled.ply colours"
    assert len({tuple(c) for c in palette.tolist()}) == len(palette), "palette colours are distinct"

    model = binvox.Binvox.read(str(d / "cells.binvox"), mode="dense")
    ijk = np.argwhere(model.numpy())
    centres = (ijk + 0.5) * model.scale / model.dims[0] + np.array(model.translate)
    expected = cells * want["pitch"]
    key = lambda a: a[np.lexsort(a.T[::-1])]
    assert centres.shape == expected.shape, ("cells.binvox", centres.shape, expected.shape)
    assert np.allclose(key(centres), key(expected), atol=1e-9 * max(1.0, np.abs(expected).max())), "cells.binvox"

    check_ellipsoids(d, want["ellipsoids"])

    print(f"numpy, plyfile, binvox and meshio read back all {8} files written by protseg")
    return 0


def check_ellipsoids(d: pathlib.Path, ellipsoids: list) -> None:
    """The ellipsoid meshes, as OBJ and PLY: same vertices and faces, every vertex on its
    ellipsoid's surface, every surface closed and oriented outward, the PLY colours the
    cluster's."""
    obj = meshio.read(d / "ellipsoids.obj")
    ply = meshio.read(d / "ellipsoids.ply")
    faces_obj = np.concatenate([c.data for c in obj.cells if c.type == "triangle"])
    faces_ply = np.concatenate([c.data for c in ply.cells if c.type == "triangle"])
    assert np.array_equal(obj.points, ply.points), "ellipsoids: OBJ and PLY vertices"
    assert np.array_equal(faces_obj, faces_ply), "ellipsoids: OBJ and PLY faces"
    plyv = plyfile.PlyData.read(d / "ellipsoids.ply")["vertex"]
    rgb = np.stack([plyv["red"], plyv["green"], plyv["blue"]], axis=1)
    start = 0
    for e in ellipsoids:
        n, t = e["vertices"], e["triangles"]
        v = obj.points[start : start + n]
        axes = np.array(e["axes"])  # rows are the axes
        local = (v - np.array(e["centre"])) @ axes.T / np.array(e["semi_axes"])
        assert np.allclose((local**2).sum(axis=1), 1.0, atol=1e-9), (e["name"], "vertices off the surface")
        f = faces_obj[(faces_obj >= start).all(axis=1) & (faces_obj < start + n).all(axis=1)] - start
        assert len(f) == t, (e["name"], "faces")
        a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
        volume = np.einsum("ij,ij->i", a - e["centre"], np.cross(b - e["centre"], c - e["centre"])).sum() / 6
        exact = 4 / 3 * np.pi * np.prod(e["semi_axes"])
        assert 0.9 * exact < volume <= exact, (e["name"], "volume", volume, exact)
        assert (rgb[start : start + n] == e["colour"]).all(), (e["name"], "colour")
        start += n
    assert start == len(obj.points), "ellipsoids: vertex count"


if __name__ == "__main__":
    sys.exit(main(pathlib.Path(sys.argv[1])))
