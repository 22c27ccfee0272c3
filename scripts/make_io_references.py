"""Writes reference files with other tools (NumPy, plyfile, binvox, meshio) for the readers.

The Rust tests (tests/tests/io_references.rs) read the committed outputs in fixtures/io/ and
compare them with expected.json, which this script writes from the same data. Rerunning it
must reproduce the committed files byte for byte (.ci/run checks that).

Usage: python scripts/make_io_references.py [OUT_DIR]   (default fixtures/io)
"""

import json
import pathlib
import sys

import binvox
import meshio
import numpy as np
import plyfile

# Seven points with values that every format represents exactly (float32-exact halves and
# quarters, negative and positive, integers for the integer dtypes).
POINTS_INT = np.array(
    [[0, 0, 0], [1, 2, 3], [-4, 5, -6], [7, -8, 9], [10, 11, 12], [-13, -14, -15], [100, 0, -100]],
    dtype=np.int64,
)
POINTS_FLOAT = POINTS_INT / 4.0 + 0.5

# A tetrahedron and a unit cube as triangle meshes (outward oriented).
TETRA_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
TETRA_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], dtype=np.int32)


def grid():
    """A 4 x 5 x 6 occupancy grid with a deterministic pattern."""
    i, j, k = np.indices((4, 5, 6))
    return ((i + 2 * j + 3 * k) % 5 == 0) | ((i == 1) & (j == 2))


def main(out: pathlib.Path) -> int:
    out.mkdir(parents=True, exist_ok=True)
    expected = {}

    def points(name, values):
        expected[name] = {"points": np.asarray(values, dtype=np.float64).tolist()}

    # NumPy: every dtype, C and Fortran order, both byte orders, occupancy grids.
    for dtype in ["<i4", "<i8", "<f4", "<f8", ">f8", ">i4"]:
        data = POINTS_INT if "i" in dtype else POINTS_FLOAT
        for order in ["C", "F"]:
            name = f"points_{dtype[1:]}_{'be' if dtype[0] == '>' else 'le'}_{order}.npy"
            np.save(out / name, np.asarray(data, dtype=dtype, order=order), allow_pickle=False)
            points(name, data)
    occupancy = grid()
    cells = np.argwhere(occupancy)  # C order of (i, j, k)
    np.save(out / "grid_bool.npy", occupancy, allow_pickle=False)
    np.save(out / "grid_uint8_F.npy", np.asfortranarray(occupancy.astype(np.uint8)), allow_pickle=False)
    points("grid_bool.npy", cells)
    points("grid_uint8_F.npy", cells)
    expected["grid_bool.npy"]["grid"] = list(occupancy.shape)

    # Text.
    np.savetxt(out / "points.xyz", POINTS_FLOAT, fmt="%.6f")
    np.savetxt(out / "points.csv", POINTS_FLOAT, fmt="%.4f", delimiter=",", header="x,y,z", comments="")
    np.savetxt(out / "points.txt", POINTS_INT, fmt="%d", delimiter="\t", header="written by numpy.savetxt")
    for name, data in [("points.xyz", POINTS_FLOAT), ("points.csv", POINTS_FLOAT), ("points.txt", POINTS_INT)]:
        points(name, data)

    # plyfile: point clouds with extra properties, three encodings; a double-precision one; a mesh.
    vertex = np.array(
        [(x, y, z, 0.25 * i, i) for i, (x, y, z) in enumerate(POINTS_FLOAT)],
        dtype=[("x", "f4"), ("y", "f4"), ("z", "f4"), ("intensity", "f4"), ("id", "u1")],
    )
    for text, byte_order, suffix in [(True, "=", "ascii"), (False, "<", "le"), (False, ">", "be")]:
        name = f"cloud_{suffix}.ply"
        el = plyfile.PlyElement.describe(vertex, "vertex")
        plyfile.PlyData([el], text=text, byte_order=byte_order, comments=["reference"]).write(out / name)
        points(name, POINTS_FLOAT)
    vd = np.array([tuple(p) for p in POINTS_FLOAT], dtype=[("x", "f8"), ("y", "f8"), ("z", "f8")])
    plyfile.PlyData([plyfile.PlyElement.describe(vd, "vertex")], text=False, byte_order="<").write(out / "cloud_double.ply")
    points("cloud_double.ply", POINTS_FLOAT)
    tv = np.array([tuple(p) for p in TETRA_V], dtype=[("x", "f4"), ("y", "f4"), ("z", "f4")])
    tf = np.array([(list(f),) for f in TETRA_F], dtype=[("vertex_indices", "i4", (3,))])
    for text, name in [(True, "tetra_ascii.ply"), (False, "tetra_le.ply")]:
        plyfile.PlyData(
            [plyfile.PlyElement.describe(tv, "vertex"), plyfile.PlyElement.describe(tf, "face")], text=text
        ).write(out / name)
        expected[name] = {"vertices": TETRA_V.tolist(), "triangles": TETRA_F.tolist()}

    # meshio: OBJ and OFF meshes.
    mesh = meshio.Mesh(TETRA_V, [("triangle", TETRA_F)])
    for name in ["tetra.obj", "tetra.off"]:
        mesh.write(out / name)
        expected[name] = {"vertices": TETRA_V.tolist(), "triangles": TETRA_F.tolist()}
    # meshio stamps the OBJ with the time of writing; drop the stamp so reruns are identical.
    obj = (out / "tetra.obj").read_text().splitlines(keepends=True)
    (out / "tetra.obj").write_text("".join(line for line in obj if not line.startswith("# Created by")))

    # binvox: a non-cubic grid in xyz order (dims written in the raw x, z, y order).
    occupancy = grid()
    model = binvox.Binvox(
        occupancy, dims=[4, 6, 5], translate=[0.5, -1.0, 2.0], scale=2.0, axis_order="xyz", mode="dense"
    )
    model.write(str(out / "grid.binvox"))
    centres = (np.argwhere(occupancy) + 0.5) * 2.0 / 4 + np.array([0.5, -1.0, 2.0])
    expected["grid.binvox"] = {"points": centres.tolist(), "grid": list(occupancy.shape), "any_order": True}

    (out / "expected.json").write_text(json.dumps(expected, indent=1, sort_keys=True) + "\n")
    print(f"wrote {len(expected)} reference files to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "fixtures/io")))
