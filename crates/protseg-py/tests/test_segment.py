"""protseg.segment against the command, keyword checks, progress, the GIL and copies."""

import threading

import numpy as np
import pytest

import protseg
from conftest import first_frames


@pytest.mark.parametrize("name", ["walk", "clap", "quadruped"])
def test_labels_are_the_commands_for_paths_and_for_arrays(name, tmp_path, cli):
    frames = first_frames(name, 6, tmp_path)
    run = tmp_path / "cli"
    cli("segment", frames, "-o", run, "-q", "--model")
    paths = sorted(frames.glob("*.npy"))
    expected = [np.load(run / "labels" / p.name) for p in paths]

    from_path = protseg.segment(frames, model=True)
    arrays = [protseg.read(p) for p in paths]
    from_arrays = protseg.segment(arrays, model=True)
    for result in (from_path, from_arrays):
        assert len(result.labels) == len(expected)
        for got, want in zip(result.labels, expected):
            assert got.dtype == np.int32
            np.testing.assert_array_equal(got, want)
    # Trajectories and events as the command's files hold them.
    rows = np.loadtxt(run / "trajectories.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(
        np.column_stack([from_path.trajectories[c] for c in ("frame", "cluster", "x", "y", "z")]),
        rows[:, :5],
    )
    assert len(from_path.events) == len(from_arrays.events)
    assert from_path.summary["parameters"]["config"]["model"] is True


def test_the_run_folder_is_kept_when_asked_and_guarded_like_the_commands(tmp_path):
    frames = first_frames("walk", 2, tmp_path)
    out = tmp_path / "run"
    result = protseg.segment(frames, out=out)
    assert result.out == out and (out / "summary.json").exists()
    with pytest.raises(ValueError, match="not empty.*force=True"):
        protseg.segment(frames, out=out)
    again = protseg.segment(frames, out=out, force=True, neighbors=12)
    assert again.summary["parameters"]["config"]["neighbors"] == 12


def test_keywords_are_checked_with_the_commands_messages(tmp_path, cli):
    frames = first_frames("walk", 1, tmp_path)
    for kwargs, flags in [
        ({"max_points": 1}, ["--max-points", "1"]),
        ({"eigenvectors": [0, 1]}, ["--eigenvectors", "0,1"]),
        ({"extremity_reach": 2.0}, ["--extremity-reach", "2"]),
        ({"persistence": 0}, ["--persistence", "0"]),
    ]:
        done = cli("segment", frames, "-o", tmp_path / "never", *flags, check=False)
        assert done.returncode == 2
        message = done.stderr.strip().removeprefix("protseg: ")
        with pytest.raises(ValueError) as caught:
            protseg.segment(frames, **kwargs)
        assert str(caught.value) == message.replace("--", "").replace("-", "_")
        assert not (tmp_path / "never").exists()
    with pytest.raises(ValueError, match="did you mean `neighbors`"):
        protseg.segment(frames, neighbours=12)
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        protseg.segment([np.zeros((10, 2))])
    with pytest.raises(ValueError, match="no frames"):
        protseg.segment([])
    with pytest.raises(ValueError, match="points are used as they are"):
        protseg.segment([protseg.read(next(frames.glob("*.npy")))], voxel_size=0.5)


def test_progress_is_reported_and_its_exceptions_come_through(tmp_path):
    frames = first_frames("walk", 3, tmp_path)
    calls = []
    protseg.segment(frames, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(1, 3), (2, 3), (3, 3)]

    def fail(done, total):
        raise KeyError("stop")

    with pytest.raises(KeyError, match="stop"):
        protseg.segment(frames, progress=fail)


def test_the_gil_is_released_while_segmenting(tmp_path):
    frames = [protseg.read(p) for p in sorted(first_frames("walk", 4, tmp_path).glob("*.npy"))]
    ticks = [0]
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks[0] += 1

    thread = threading.Thread(target=count)
    # Without the GIL released, the counting thread would run only at the callbacks.
    seen = []
    thread.start()
    try:
        protseg.segment(frames, threads=1, progress=lambda d, t: seen.append(ticks[0]))
    finally:
        stop.set()
        thread.join()
    gains = np.diff([0] + seen)
    assert (gains > 1000).all(), gains


def test_contiguous_float64_frames_are_not_copied():
    a = np.zeros((10, 3))
    assert protseg._points(a, "a") is a
    b = np.zeros((10, 3), dtype=np.float32)
    assert protseg._points(b, "b").dtype == np.float64
    c = np.zeros((3, 10)).T
    assert protseg._points(c, "c").flags["C_CONTIGUOUS"]


def test_scores_of_arrays_and_of_folders(tmp_path, cli):
    import json

    from conftest import FIXTURES

    result = protseg.segment(FIXTURES / "walk" / "manifest.json", out=tmp_path / "run")
    perfect = protseg.scores(result.labels, result.labels)
    assert perfect["mean"]["consistency"] == 1.0
    assert perfect["mean"]["coarsening"] == 1.0
    # A run folder against a fixture: what `protseg eval` prints.
    scored = protseg.scores(result.out, FIXTURES / "walk")
    printed = json.loads(cli("eval", "--pred", result.out, "--truth", FIXTURES / "walk").stdout)
    # The command's first (here only) run is the top level's; the same scores to the bit.
    assert printed["runs"][0]["mean"] == printed["mean"]
    assert scored == {"frames": printed["frames"], "mean": printed["mean"]}
    # Arrays against the fixture's truth: the same consistency and coarsening.
    truth = [np.load(FIXTURES / "walk" / "truth" / f"{s}.npy") for s in result.stems]
    by_arrays = protseg.scores(result.labels, truth)
    for key in ("consistency", "coarsening", "consistency_min"):
        assert by_arrays["mean"][key] == pytest.approx(printed["mean"][key], abs=1e-12), key
    with pytest.raises(ValueError, match="predicted frames"):
        protseg.scores(result.labels, result.labels[:2])


def test_read_gives_the_commands_points(tmp_path, cli):
    import json

    for path in sorted((protseg_root() / "fixtures" / "io").iterdir()):
        if path.suffix not in (".npy", ".xyz", ".ply", ".binvox", ".obj", ".off", ".csv"):
            continue
        done = cli("info", path, check=False)
        if done.returncode != 0:
            with pytest.raises(ValueError):
                protseg.read(path)
            continue
        points = protseg.read(path)
        info = json.loads(done.stdout)
        assert points.shape == (info["points"], 3), path.name
        if len(points):
            np.testing.assert_allclose(points.min(axis=0), info["bbox_min"])
            np.testing.assert_allclose(points.max(axis=0), info["bbox_max"])


def protseg_root():
    from conftest import ROOT

    return ROOT
