"""The README's Python and quick-start sections, run as written (from the repository's root, with
`protseg` the command under test)."""

import json
import os
import re
import subprocess
import sys

from conftest import ROOT, protseg_command
from test_viewer import browser, drawn_pixels  # noqa: F401 (a fixture)


def section(title):
    text = (ROOT / "README.md").read_text()
    start = text.index(f"## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end > 0 else len(text)]


def blocks(text, language):
    return re.findall(rf"```{language}\n(.*?)```", text, re.S)


def test_the_python_section_runs(tmp_path):
    (code,) = blocks(section("Python"), "python")
    assert len(code.strip().splitlines()) <= 10, "a ten-line example"
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=600,
        env={**os.environ, "PYTHONPATH": ""},
    )
    assert done.returncode == 0, done.stderr
    first, second = done.stdout.splitlines()
    frames, dtype, consistency = first.split()
    assert (int(frames), dtype) == (20, "int32")
    assert float(consistency) > 0.98
    assert second.startswith("(2597, 3)")
    # The install lines name the package's folder.
    (install,) = blocks(section("Install"), "sh")
    assert "pip install crates/protseg-py" in install


def test_the_quick_start_runs(tmp_path, browser):  # noqa: F811
    (commands,) = blocks(section("Quick start on your own frames"), "sh")
    os.symlink(ROOT / "fixtures", tmp_path / "fixtures")
    command = " ".join(protseg_command())
    for line in commands.strip().splitlines():
        line = line.split("#")[0].strip()
        assert line.startswith("protseg ")
        done = subprocess.run(
            command + line[len("protseg"):], shell=True, cwd=tmp_path, capture_output=True, text=True
        )
        assert done.returncode == 0, (line, done.stderr)
    assert len(list((tmp_path / "walk-ply").glob("*.ply"))) == 20
    scores = json.loads((tmp_path / "walk-scores.json").read_text())
    assert scores["mean"]["consistency"] > 0.98
    browser.get((tmp_path / "walk.html").as_uri())
    assert browser.execute_script("return window.protsegViewer.frames") == 20
    assert drawn_pixels(browser) > 2000
    assert [e for e in browser.get_log("browser") if e["level"] == "SEVERE"] == []
