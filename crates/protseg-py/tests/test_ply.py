"""`protseg export --ply` and `segment --ply`, read back by plyfile and trimesh."""

import numpy as np
import plyfile
import trimesh

from conftest import first_frames


def test_labelled_ply_reads_back_in_plyfile_and_trimesh(tmp_path, cli):
    frames = first_frames("walk", 4, tmp_path)
    run = tmp_path / "run"
    ply = tmp_path / "ply"
    cli("segment", frames, "-o", run, "-q", "--ply", ply)
    colour_of = {}
    for path in sorted(frames.glob("*.npy")):
        points = np.load(path).astype(np.float64)
        labels = np.load(run / "labels" / path.name)
        data = plyfile.PlyData.read(ply / f"{path.stem}.ply")
        vertex = data["vertex"]
        assert len(vertex) == len(points)
        np.testing.assert_array_equal(vertex["label"], labels)
        xyz = np.column_stack([vertex["x"], vertex["y"], vertex["z"]])
        np.testing.assert_allclose(xyz, points, rtol=1e-6)
        rgb = np.column_stack([vertex["red"], vertex["green"], vertex["blue"]])
        for label, colour in zip(labels, map(tuple, rgb)):
            assert colour_of.setdefault(int(label), colour) == colour, "one colour per id"
        # trimesh reads it as a point cloud with the same points and colours.
        cloud = trimesh.load(ply / f"{path.stem}.ply")
        assert isinstance(cloud, trimesh.PointCloud)
        np.testing.assert_allclose(np.asarray(cloud.vertices), points, rtol=1e-6)
        np.testing.assert_array_equal(np.asarray(cloud.colors)[:, :3], rgb)
    assert len(colour_of) == len(set(colour_of.values())), "distinct ids, distinct colours"
    # The export command writes the same files.
    again = tmp_path / "again"
    cli("export", run, "--ply", again, "-q")
    for path in sorted(ply.iterdir()):
        assert (again / path.name).read_bytes() == path.read_bytes()
