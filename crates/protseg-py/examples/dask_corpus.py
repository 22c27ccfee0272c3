"""Segment a corpus of sequences with Dask distributed: one task per sequence, the results
gathered into one table (one row per sequence).

    python dask_corpus.py CORPUS [--scheduler tcp://host:8786] [--workers 2] [--out table.csv]

CORPUS is a folder whose sub-folders are sequences (a folder of frame files, or a fixture
with a manifest.json). Without --scheduler a LocalCluster with --workers worker processes
runs here; with it, the same tasks go to that cluster's workers (each needs `pip install
protseg` and the corpus at the same path). Extra segmentation options go through --option
KEY=VALUE (e.g. --option neighbors=14), as protseg.segment's keyword arguments.
"""

from __future__ import annotations

import argparse
import csv
import json
import pathlib
import sys
import time
from typing import Any, Optional


def sequence_input(folder: pathlib.Path) -> pathlib.Path:
    """What protseg reads for a sequence folder: its manifest.json when it has one."""
    manifest = folder / "manifest.json"
    return manifest if manifest.is_file() else folder


def segment_one(folder: str, out: Optional[str] = None, **config: Any) -> dict:
    """One task: segments the sequence in `folder` and returns its row of the table."""
    import protseg

    path = pathlib.Path(folder)
    started = time.perf_counter()
    result = protseg.segment(sequence_input(path), out=out, **config)
    row = {
        "sequence": path.name,
        "frames": len(result.labels),
        "points": int(sum(len(l) for l in result.labels)),
        "clusters": round(sum(f["clusters"] for f in result.summary["frames"]) / len(result.labels), 3),
        "events": len(result.events),
        "failed_frames": result.summary["failed_frames"],
        "seconds": round(time.perf_counter() - started, 3),
    }
    truth = path / "truth"
    if (path / "manifest.json").is_file() and truth.is_dir():
        import numpy as np

        labels = [np.load(truth / f"{stem}.npy") for stem in result.stems]
        mean = protseg.scores(result.labels, labels)["mean"]
        row["consistency"] = mean["consistency"]
        row["coarsening"] = mean["coarsening"]
    return row


def run_corpus(corpus: pathlib.Path, client, **config: Any) -> list:
    """Submits one task per sequence of `corpus` to the Dask `client`; the rows in name order."""
    folders = sorted(str(p) for p in corpus.iterdir() if p.is_dir())
    futures = [client.submit(segment_one, folder, pure=False, **config) for folder in folders]
    return client.gather(futures)


def write_table(rows: list, path: pathlib.Path) -> None:
    """The rows as CSV, one column per key any row has."""
    columns = list(dict.fromkeys(key for row in rows for key in row))
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)


def main(argv: Optional[list] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("corpus", type=pathlib.Path)
    parser.add_argument("--scheduler", help="a running scheduler's address; default: a LocalCluster")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("corpus.csv"))
    parser.add_argument("--option", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args(argv)
    config = {}
    for option in args.option:
        key, _, value = option.partition("=")
        try:
            config[key] = json.loads(value)
        except json.JSONDecodeError:
            config[key] = value

    from dask.distributed import Client, LocalCluster

    if args.scheduler:
        client = Client(args.scheduler)
        cluster = None
    else:
        # One thread per worker process: protseg runs its own threads inside each task.
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True)
        client = Client(cluster)
    try:
        rows = run_corpus(args.corpus, client, **config)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    write_table(rows, args.out)
    print(f"{len(rows)} sequences -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
