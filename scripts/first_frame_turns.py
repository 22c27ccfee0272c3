"""How much a first frame's segmentation depends on the body's orientation.

    python scripts/first_frame_turns.py MESH OUT --voxel-size H [--protseg BIN] [-- SEGMENT-OPTIONS]

MESH is one frame as an .obj mesh. It is turned about each axis by several angles (about y by
30, 90 and 135 degrees, about x by 20, about z by 45), each turned copy is written under OUT,
voxelised at the pitch H and segmented as a sequence's first frame by `protseg segment` (with
SEGMENT-OPTIONS, if any), and each mesh vertex takes the label of its nearest voxel. The turned
copy's ids are matched to the unturned one's by overlap (largest overlaps first, one id each);
the script prints the share of vertices whose matched label differs and the number of parts.
A 90-degree turn maps the voxel grid onto itself, so its voxels are the unturned ones, turned;
any other angle voxelises the body anew.
Needs numpy, scipy and plyfile (scripts/requirements-sklearn.txt, requirements-python.txt).
"""

import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np
from plyfile import PlyData
from scipy.spatial import cKDTree

TURNS = [("y", 0), ("y", 30), ("y", 90), ("y", 135), ("x", 20), ("z", 45)]


def rotation(axis, degrees):
    t = np.radians(degrees)
    c, s = np.cos(t), np.sin(t)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def turned_labels(lines, vertices, turn, out, a, options):
    """The labels of the mesh's vertices once the mesh is turned by `turn` and segmented."""
    r = rotation(*turn)
    moved = iter(vertices @ r.T)
    text = []
    for line in lines:
        if line.startswith("v "):
            x, y, z = next(moved)
            text.append(f"v {x:.9f} {y:.9f} {z:.9f}")
        else:
            text.append(line)
    here = out / f"{turn[0]}{turn[1]}"
    (here / "in").mkdir(parents=True)
    (here / "in" / "0001.obj").write_text("\n".join(text))
    run = [a.protseg, "segment", str(here / "in"), "-o", str(here / "run"), "-q"]
    subprocess.run(run + ["--voxel-size", str(a.voxel_size)] + options, check=True)
    subprocess.run([a.protseg, "export", str(here / "run"), "-o", str(here / "ply"), "-q"], check=True)
    v = PlyData.read(str(here / "ply" / "0001.ply"))["vertex"].data
    voxels = np.stack([v["x"], v["y"], v["z"]], 1).astype(float)
    _, nearest = cKDTree(voxels).query(vertices @ r.T)
    return np.asarray(v["label"])[nearest]


def matched(before, after):
    """`after`'s ids renamed to `before`'s, largest overlaps first, one id each (-2: none)."""
    pairs = sorted(
        ((int(np.sum((before == b) & (after == c))), b, c) for b in np.unique(before) for c in np.unique(after)),
        key=lambda p: (-p[0], p[1], p[2]),
    )
    name, used = {}, set()
    for n, b, c in pairs:
        if n > 0 and c not in name and b not in used:
            name[c] = b
            used.add(b)
    return np.array([name.get(c, -2) for c in after])


def main():
    argv = sys.argv[1:]
    options = argv[argv.index("--") + 1 :] if "--" in argv else []
    argv = argv[: argv.index("--")] if "--" in argv else argv
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mesh", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--voxel-size", type=float, required=True)
    ap.add_argument("--protseg", default="target/release/protseg")
    a = ap.parse_args(argv)
    if a.out.exists() and any(a.out.iterdir()):
        sys.exit(f"{a.out} is not empty")
    lines = a.mesh.read_text().splitlines()
    vertices = np.array([[float(x) for x in line.split()[1:4]] for line in lines if line.startswith("v ")])
    labels = [turned_labels(lines, vertices, turn, a.out, a, options) for turn in TURNS]
    print("turn\tvertices changed\tparts")
    for turn, l in zip(TURNS, labels):
        changed = np.mean(matched(labels[0], l) != labels[0])
        print(f"{turn[0]} {turn[1]}\t{changed:.3f}\t{len(np.unique(l))}")


if __name__ == "__main__":
    main()
