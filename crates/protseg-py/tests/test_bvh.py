"""`protseg export --bvh / --poses / --angles`, the BVH read back by bvhio (a BVH library we
did not write) and its forward kinematics checked against our poses and the generator's
joints."""

import collections
import csv
import json
import pathlib

import bvhio
import numpy as np

from conftest import FIXTURES, first_frames


def rotation(q):
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def test_the_bvh_skeleton_moves_with_the_parts_and_near_the_true_joints(tmp_path, cli):
    fixture = FIXTURES / "walk"
    manifest = json.loads((fixture / "manifest.json").read_text())
    run = tmp_path / "run"
    cli("segment", fixture, "-o", run, "-q")
    bvh, poses_csv, angles_csv = tmp_path / "walk.bvh", tmp_path / "poses.csv", tmp_path / "angles.csv"
    cli("export", run, "--bvh", bvh, "--poses", poses_csv, "--angles", angles_csv, "-q")

    root = bvhio.readAsHierarchy(str(bvh))
    nodes = [joint for joint, _, _ in root.layout()]
    frames = len(manifest["frames"])
    assert len(root.Keyframes) == frames
    text = bvh.read_text()
    assert f"Frame Time: {1 / manifest['frame_rate']:.6f}" in text

    poses = collections.defaultdict(dict)
    with open(poses_csv) as f:
        for row in csv.DictReader(f):
            poses[int(row["frame"])][int(row["id"])] = row
    root.loadPose(0)
    rest = {n.Name: np.array(list(n.PositionWorld)) for n in nodes}

    # Our ids named by the truth's limbs on the first frame (majority of voxels).
    ours = np.load(run / "labels" / f"{manifest['frames'][0]}.npy")
    truth = np.load(fixture / "truth" / f"{manifest['frames'][0]}.npy")
    limbs = manifest["apriori"]["limbs"]
    count = collections.Counter(
        (int(o), limbs[manifest["links"][t]]) for o, t in zip(ours, truth) if o >= 0 and t >= 0
    )
    limb_of = {}
    for (o, limb), _ in count.most_common():
        limb_of.setdefault(o, limb)

    def pose_of(row):
        r = rotation([float(row[k]) for k in ("qw", "qx", "qy", "qz")])
        return r, np.array([float(row[k]) for k in ("tx", "ty", "tz")])

    held, off_truth = {}, []
    for t in range(frames):
        held.update(poses[t])
        root.loadPose(t)
        # Our poses' chain, parents first: the root where its pose carries it, every other
        # node its rest offset from its parent turned by the parent's rotation.
        expected = {}
        for n in nodes:
            r, shift = pose_of(held[int(n.Name.split("_")[1])])
            if n.Parent is None:
                expected[n.Name] = r @ rest[n.Name] + shift
            else:
                pr, _ = pose_of(held[int(n.Parent.Name.split("_")[1])])
                offset = rest[n.Name] - rest[n.Parent.Name]
                expected[n.Name] = expected[n.Parent.Name] + pr @ offset
        for n in nodes[1:]:
            at = np.array(list(n.PositionWorld))
            # bvhio's forward kinematics agree (the file holds six decimals).
            np.testing.assert_allclose(at, expected[n.Name], atol=1e-4)
            limb = limb_of[int(n.Name.split("_")[1])]
            base = manifest["protrusions"][limb][0]
            true_joint = manifest["joint_positions"][t][manifest["joints"].index(base)]
            off_truth.append(np.linalg.norm(at - np.array(true_joint)))
    # Measured 2.01 voxels on average, 2.97 at worst (docs/experiments/2026-12-23-fitted-joints.md):
    # a joint is fitted to where the two parts' voxels meet in every frame, which is where the
    # segmentation cuts, a voxel or two off the generator's bone ends.
    assert np.mean(off_truth) < 2.2, np.mean(off_truth)
    assert np.max(off_truth) < 3.2, np.max(off_truth)

    with open(angles_csv) as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == frames * (len(nodes) - 1)
    assert all(0 <= float(r["degrees"]) <= 180 for r in rows)


def test_a_bvh_needs_a_frame_rate_when_the_input_does_not_say(tmp_path, cli):
    frames = first_frames("walk", 3, tmp_path)
    run = tmp_path / "run"
    cli("segment", frames, "-o", run, "-q")
    done = cli("export", run, "--bvh", tmp_path / "a.bvh", check=False)
    assert done.returncode == 2
    assert "--fps" in done.stderr
    assert not (tmp_path / "a.bvh").exists()
    cli("export", run, "--bvh", tmp_path / "a.bvh", "--fps", "30", "-q")
    assert "Frame Time: 0.033333" in (tmp_path / "a.bvh").read_text()
    # An existing file is kept unless --force.
    done = cli("export", run, "--bvh", tmp_path / "a.bvh", "--fps", "30", check=False)
    assert done.returncode == 2


def test_the_packages_poses_are_the_commands(tmp_path, cli):
    import protseg

    frames = first_frames("walk", 5, tmp_path)
    arrays = [np.load(p).astype(np.float64) for p in sorted(frames.glob("*.npy"))]
    from_arrays = protseg.segment(arrays)
    from_folder = protseg.segment(frames, out=tmp_path / "run")
    # Without out=, the temporary run is kept until the poses are fitted, then removed.
    from_files = protseg.segment(frames)
    kept = pathlib.Path(from_files._keep.name)
    assert kept.exists()
    cli("export", tmp_path / "run", "--poses", tmp_path / "poses.csv", "-q")
    with open(tmp_path / "poses.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(from_files.poses) == len(rows) and not kept.exists()
    for result in (from_arrays, from_folder, from_files):
        poses = result.poses
        assert len(poses) == len(rows)
        assert set(poses["frame"]) == set(range(5))
        for got, row in zip(poses, rows):
            assert (got["frame"], got["id"]) == (int(row["frame"]), int(row["id"]))
            for k in ("qw", "qx", "qy", "qz", "tx", "ty", "tz", "residual"):
                assert abs(got[k] - float(row[k])) < 1e-6
