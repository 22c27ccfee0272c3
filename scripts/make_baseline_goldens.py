"""Golden files of scikit-learn's GaussianMixture and Isomap for the Rust tests
(tests/tests/baselines.rs).

Writes to OUT/:

- em_points.npy, em_labels.npy: frame 0 of the committed walk fixture (float64) and its
  `limbs` segments as the starting hard labels;
- em.json: GaussianMixture(covariance_type="full", reg_covar=1e-6, tol=1e-3, max_iter=100)
  started from the moments of those labels: lower_bound_, n_iter_, score(X);
- isomap_points.npy: the walk's frame-0 voxels with even coordinates (a coarser grid),
  jittered by +-0.1 voxel with a fixed seed so that no two neighbour distances tie;
- isomap.npy: Isomap(n_neighbors=10, n_components=3).embedding_ of those points.

With --check DIR, also compares OUT against DIR (the committed goldens) and fails when they
drift beyond 1e-9 (relative, EM) or 1e-7 (Isomap, up to each column's sign).

Usage: python scripts/make_baseline_goldens.py OUT [--check fixtures/baselines]
"""

import json
import pathlib
import sys

import numpy as np
from sklearn.manifold import Isomap
from sklearn.mixture import GaussianMixture

ROOT = pathlib.Path(__file__).resolve().parent.parent
REG = 1e-6


def moments(points, labels, k):
    resp = np.zeros((len(points), k))
    resp[np.arange(len(points)), labels] = 1.0
    counts = resp.sum(axis=0) + 10 * np.finfo(float).eps
    means = resp.T @ points / counts[:, None]
    covs = np.empty((k, 3, 3))
    for j in range(k):
        d = points - means[j]
        covs[j] = (resp[:, j, None] * d).T @ d / counts[j]
        covs[j].flat[::4] += REG
    return counts / len(points), means, covs


def make(out):
    fx = ROOT / "fixtures" / "walk"
    manifest = json.loads((fx / "manifest.json").read_text())
    points = np.load(fx / "frames" / "0000.npy").astype(np.float64)
    truth = np.load(fx / "truth" / "0000.npy")
    limbs = manifest["apriori"]["limbs"]
    names = sorted(set(limbs.values()))
    labels = np.array([names.index(limbs[manifest["links"][t]]) for t in truth], dtype=np.int32)
    np.save(out / "em_points.npy", points)
    np.save(out / "em_labels.npy", labels)
    weights, means, covs = moments(points, labels, len(names))
    gm = GaussianMixture(
        n_components=len(names),
        covariance_type="full",
        reg_covar=REG,
        tol=1e-3,
        max_iter=100,
        weights_init=weights,
        means_init=means,
        precisions_init=np.linalg.inv(covs),
    ).fit(points)
    (out / "em.json").write_text(
        json.dumps(
            {
                "components": len(names),
                "lower_bound": float(gm.lower_bound_),
                "iterations": int(gm.n_iter_),
                "score": float(gm.score(points)),
            },
            indent=1,
        )
        + "\n"
    )
    coarse = points[(points % 2 == 0).all(axis=1)]
    rng = np.random.default_rng(7)
    coarse = coarse + rng.uniform(-0.1, 0.1, coarse.shape)
    np.save(out / "isomap_points.npy", coarse)
    np.save(out / "isomap.npy", Isomap(n_neighbors=10, n_components=3).fit(coarse).embedding_)


def check(out, committed):
    a = json.loads((out / "em.json").read_text())
    b = json.loads((committed / "em.json").read_text())
    bad = a["iterations"] != b["iterations"]
    for key in ["lower_bound", "score"]:
        if abs(a[key] - b[key]) > 1e-9 * abs(b[key]):
            bad = True
    x, y = np.load(out / "isomap.npy"), np.load(committed / "isomap.npy")
    signs = np.sign((x * y).sum(axis=0))
    drift = np.abs(x * signs - y).max() / np.abs(y).max()
    print(f"EM: {a['lower_bound']} vs {b['lower_bound']}; Isomap drift {drift:.1e}")
    return 1 if bad or drift > 1e-7 else 0


def main():
    out = pathlib.Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    make(out)
    if "--check" in sys.argv:
        sys.exit(check(out, pathlib.Path(sys.argv[sys.argv.index("--check") + 1])))


if __name__ == "__main__":
    main()
