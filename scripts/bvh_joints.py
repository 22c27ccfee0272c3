"""How far the joints of `protseg export --bvh` are from a fixture generator's joints.

    python scripts/bvh_joints.py RUN.bvh RUN_DIR FIXTURE_DIR

Reads the BVH with bvhio (scripts/requirements-python.txt), names each of our parts by the
ground-truth limb it overlaps most in the first frame, and compares every node's position from
bvhio's forward kinematics, frame by frame, with the generator's joint at the base of that limb
(the manifest's `joint_positions`, in voxels). Prints the mean and largest distance per limb
and over all.
"""

import collections
import json
import sys

import bvhio
import numpy as np


def main(bvh, run, fixture):
    m = json.loads(open(f"{fixture}/manifest.json").read())
    first = m["frames"][0]
    ours = np.load(f"{run}/labels/{first}.npy")
    truth = np.load(f"{fixture}/truth/{first}.npy")
    limbs = m["apriori"]["limbs"]
    count = collections.Counter(
        (int(o), limbs[m["links"][t]]) for o, t in zip(ours, truth) if o >= 0 and t >= 0
    )
    limb_of = {}
    for (o, limb), _ in count.most_common():
        limb_of.setdefault(o, limb)
    root = bvhio.readAsHierarchy(bvh)
    nodes = [j for j, _, _ in root.layout()][1:]
    off = collections.defaultdict(list)
    for t in range(len(m["frames"])):
        root.loadPose(t)
        for n in nodes:
            limb = limb_of[int(n.Name.split("_")[1])]
            if limb not in m["protrusions"]:
                continue
            base = m["protrusions"][limb][0]
            joint = np.array(m["joint_positions"][t][m["joints"].index(base)])
            off[limb].append(np.linalg.norm(np.array(list(n.PositionWorld)) - joint))
    for limb, d in off.items():
        print(f"  {limb:8s} mean {np.mean(d):.2f} max {np.max(d):.2f}")
    every = np.concatenate([np.array(d) for d in off.values()])
    print(f"against the generator's joints: mean {every.mean():.2f}, worst {every.max():.2f} voxels")


if __name__ == "__main__":
    main(*sys.argv[1:4])
