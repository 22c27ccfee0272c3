"""Shared helpers of the Python package's tests: the repository, its fixtures and the
`protseg` command (PROTSEG_BIN, or built with cargo when not given)."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
FIXTURES = ROOT / "fixtures"


def protseg_command():
    """The `protseg` binary: $PROTSEG_BIN, or the workspace's, built if needed."""
    given = os.environ.get("PROTSEG_BIN")
    if given:
        return [given]
    subprocess.run(["cargo", "build", "--quiet", "-p", "protseg"], cwd=ROOT, check=True)
    return [str(ROOT / "target" / "debug" / "protseg")]


@pytest.fixture(scope="session")
def cli():
    """Runs the command with these arguments; fails the test on a non-zero status."""
    command = protseg_command()

    def run(*args, check=True):
        done = subprocess.run(command + [str(a) for a in args], capture_output=True, text=True)
        if check and done.returncode != 0:
            raise AssertionError(f"protseg {' '.join(map(str, args))}: {done.stderr}")
        return done

    return run


def first_frames(name, n, dir):
    """The first n frames of a committed fixture, copied into a folder of their own."""
    import json
    import shutil

    frames = dir / name
    frames.mkdir(parents=True)
    manifest = json.loads((FIXTURES / name / "manifest.json").read_text())
    for stem in manifest["frames"][:n]:
        shutil.copy(FIXTURES / name / "frames" / f"{stem}.npy", frames / f"{stem}.npy")
    return frames
