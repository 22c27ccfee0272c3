"""Reads the files protseg writes with NumPy, plyfile and binvox, and checks their contents.

Usage: cargo xtask io-samples DIR && python scripts/check_written.py DIR
"""

import json
import pathlib
import sys

import binvox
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

    print(f"numpy, plyfile and binvox read back all {6} files written by protseg")
    return 0


if __name__ == "__main__":
    sys.exit(main(pathlib.Path(sys.argv[1])))
