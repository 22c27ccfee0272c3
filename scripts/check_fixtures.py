"""Reads every committed fixture with NumPy, independently of the Rust reader.

Checks what the file contract promises: `frames/<stem>.npy` are (N, 3) int32 arrays,
`truth/<stem>.npy` are (N,) int32 arrays of link ids (or -1), the manifest names every frame,
and every a-priori segmentation maps every link. Exits non-zero on the first violation.

Usage: python scripts/check_fixtures.py [FIXTURES_DIR]
"""

import json
import pathlib
import sys

import numpy as np


def check(root: pathlib.Path) -> int:
    count = 0
    for manifest_path in sorted(root.glob("*/manifest.json")):
        fixture = manifest_path.parent
        manifest = json.loads(manifest_path.read_text())
        links = manifest["links"]
        assert manifest["voxel_size"] > 0, fixture
        assert len(manifest["visible_protrusions"]) == len(manifest["frames"]), fixture
        for stem in manifest["frames"]:
            points = np.load(fixture / "frames" / f"{stem}.npy")
            truth = np.load(fixture / "truth" / f"{stem}.npy")
            assert points.dtype == np.int32 and points.ndim == 2 and points.shape[1] == 3, (fixture, stem, points.dtype, points.shape)
            assert truth.dtype == np.int32 and truth.shape == (points.shape[0],), (fixture, stem, truth.shape)
            assert truth.min() >= -1 and truth.max() < len(links), (fixture, stem)
            assert len({tuple(p) for p in points.tolist()}) == len(points), (fixture, stem, "duplicate voxels")
        for name, mapping in manifest.get("apriori", {}).items():
            assert set(mapping) == set(links), (fixture, name)
        count += 1
    if count == 0:
        print(f"no fixtures found under {root}", file=sys.stderr)
        return 1
    print(f"numpy read {count} fixtures under {root}: all as the contract says")
    return 0


if __name__ == "__main__":
    sys.exit(check(pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "fixtures")))
