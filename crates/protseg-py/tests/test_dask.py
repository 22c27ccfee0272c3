"""The Dask example on three fixtures with a two-worker LocalCluster: one task per sequence,
one table, the same rows as protseg.segment gives in this process."""

import csv
import importlib.util
import shutil

import pytest

from conftest import FIXTURES, ROOT




def load_example():
    path = ROOT / "crates" / "protseg-py" / "examples" / "dask_corpus.py"
    spec = importlib.util.spec_from_file_location("dask_corpus", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_corpus_on_a_two_worker_local_cluster(tmp_path):
    corpus = tmp_path / "corpus"
    for name in ["walk", "clap", "wave"]:
        shutil.copytree(FIXTURES / name, corpus / name)
    example = load_example()
    table = tmp_path / "corpus.csv"
    assert example.main([str(corpus), "--workers", "2", "--out", str(table), "--option", "threads=1"]) == 0
    with open(table, newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["sequence"] for r in rows] == ["clap", "walk", "wave"]
    for row in rows:
        here = example.segment_one(str(corpus / row["sequence"]), threads=1)
        assert int(row["frames"]) == here["frames"]
        assert float(row["consistency"]) == pytest.approx(here["consistency"], abs=1e-12)
        assert float(row["consistency"]) > 0.9
