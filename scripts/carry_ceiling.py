"""What carrying labels could reach with the true motion: an upper bound for the carrier.

    python scripts/carry_ceiling.py RUN FRAMES OUT [--bones SSD] [--protseg BIN]

RUN is a `protseg segment` output on FRAMES, a folder of .obj meshes with one connectivity
(vertex i is the same point of the body in every frame, as in ../shared/data). From RUN's
first-frame labels, two label sequences are made with the meshes' own motion instead of any
fit, written as copies of RUN under OUT, and scored by `protseg eval` beside RUN itself:

- `true-step`: frame to frame, as the carrier does: each voxel of the last frame moved by its
  nearest vertex's displacement, each voxel of the frame labelled as the nearest moved voxel;
- `true-template`: the first frame's voxels, each moved from the first frame by the mean
  displacement of its 8 nearest vertices (inverse-distance weights), label the frame's voxels
  (nearest); labels never pass from voxel to voxel, so they cannot wear away.

The gap between RUN and `true-step` is what the carrier's motion estimates lose; the gap
between `true-step` and `true-template` is what relabelling the voxels of every frame loses.
Needs numpy, scipy and plyfile (scripts/requirements-sklearn.txt, requirements-python.txt).
"""

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
from plyfile import PlyData
from scipy.spatial import cKDTree


def vertices(path):
    with open(path) as f:
        return np.array([[float(x) for x in line.split()[1:4]] for line in f if line.startswith("v ")])


def voxels(path):
    v = PlyData.read(str(path))["vertex"].data
    return np.stack([v["x"], v["y"], v["z"]], 1).astype(float)


def true_step(frames, meshes, first):
    labels, out = first, [first]
    for (p0, v0), (p1, v1) in zip(zip(frames, meshes), zip(frames[1:], meshes[1:])):
        _, j = cKDTree(v0).query(p0)
        moved = p0 + (v1 - v0)[j]
        _, k = cKDTree(moved).query(p1)
        labels = labels[k]
        out.append(labels)
    return out


def true_template(frames, meshes, first):
    d, j = cKDTree(meshes[0]).query(frames[0], k=8)
    w = 1.0 / (d + 1e-9)
    w /= w.sum(1, keepdims=True)
    out = [first]
    for p, v in zip(frames[1:], meshes[1:]):
        moved = frames[0] + ((v - meshes[0])[j] * w[:, :, None]).sum(1)
        _, k = cKDTree(moved).query(p)
        out.append(first[k])
    return out


def score(protseg, run, frames_dir, bones):
    cmd = [protseg, "eval", "--pred", str(run), "--truth", str(frames_dir)]
    if bones:
        cmd += ["--bones", str(bones)]
    mean = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)["mean"]
    b = mean.get("bones") or {}
    return mean.get("vertex_consistency"), b.get("consistency"), b.get("consistency_min")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("frames", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--bones", type=Path)
    ap.add_argument("--protseg", default="target/debug/protseg")
    a = ap.parse_args()
    if a.out.exists() and any(a.out.iterdir()):
        sys.exit(f"{a.out} is not empty")
    ply = a.out / "ply"
    subprocess.run([a.protseg, "export", str(a.run), "--input", str(a.frames), "-o", str(ply), "-q"], check=True)
    stems = sorted(p.stem for p in ply.glob("*.ply"))
    frames = [voxels(ply / f"{s}.ply") for s in stems]
    meshes = [vertices(a.frames / f"{s}.obj") for s in stems]
    first = np.load(a.run / "labels" / f"{stems[0]}.npy")
    print("labels\tvertex consistency\tconsistency (bones)\tlowest frame")
    f = lambda x: "-" if x is None else f"{x:.3f}"
    print("run", *map(f, score(a.protseg, a.run, a.frames, a.bones)), sep="\t")
    for name, carry in [("true-step", true_step), ("true-template", true_template)]:
        dest = a.out / name
        shutil.copytree(a.run, dest)
        for s, labels in zip(stems, carry(frames, meshes, first)):
            np.save(dest / "labels" / f"{s}.npy", labels.astype("<i4"))
        print(name, *map(f, score(a.protseg, dest, a.frames, a.bones)), sep="\t")


if __name__ == "__main__":
    main()
