"""Golden files of scikit-learn's LLE for the Rust tests (tests/tests/lle_golden.rs).

For a few committed fixture frames, jittered slightly (uniform +-0.05 voxel, fixed seed) so
that no two neighbour distances tie, writes to OUT/<case>/:

- points.npy       the jittered points (float64), the input of both implementations;
- embedding.npy    LocallyLinearEmbedding(eigen_solver="arpack", method="standard").embedding_;
- eigenvalues.npy  the eigenvalues 1..d+1 of scikit-learn's own M (barycenter weights),
                   by scipy's ARPACK in shift-invert mode (d+1 gives the gap after d);
- params.json      k, reg, d.

With --check DIR, also compares OUT against DIR (the committed goldens) and fails when they
drift: eigenvalues beyond a relative 1e-5, embeddings beyond a principal angle of 1e-5. A
rerun with the pinned packages gave eigenvalues up to a relative 7e-7 and embeddings 2e-7
radians away from the goldens committed earlier, with the same points: wave's smallest
eigenvalue, 6e-11, lies within a few hundred roundings of an `M` whose entries are of order
1, so the earlier bounds (1e-8 and 1e-6) failed on rounding alone. A change of the reference
moves them far more (reg ten times larger: eigenvalues a relative 470 to 1,100 away, the
embeddings 0.4 to 1.6 radians), and the Rust tests compare against the goldens at a relative
1e-6 and 1e-3 radians.

Usage: python scripts/make_lle_goldens.py OUT [--check fixtures/lle]
"""

import json
import pathlib
import sys

import numpy as np
import scipy.sparse
from scipy.sparse.linalg import eigsh
from sklearn.manifold import LocallyLinearEmbedding
from sklearn.manifold._locally_linear import barycenter_kneighbors_graph

CASES = [
    # (name, fixture, frame, k, d)
    ("walk", "walk", "0000", 15, 3),
    ("quadruped", "quadruped", "0000", 12, 3),
    ("wave", "wave", "0010", 18, 3),
]
REG = 1e-3


def principal_angle(a, b):
    qa, _ = np.linalg.qr(a)
    qb, _ = np.linalg.qr(b)
    s = np.linalg.svd(qa.T @ qb, compute_uv=False)
    return float(np.arccos(np.clip(s.min(), -1.0, 1.0)))


def make(root: pathlib.Path, out: pathlib.Path):
    for name, fixture, frame, k, d in CASES:
        target = out / name
        target.mkdir(parents=True, exist_ok=True)
        grid = np.load(root / "fixtures" / fixture / "frames" / f"{frame}.npy").astype(np.float64)
        rng = np.random.default_rng(sum(map(ord, name)))
        points = grid + rng.uniform(-0.05, 0.05, size=grid.shape)
        np.save(target / "points.npy", points, allow_pickle=False)
        lle = LocallyLinearEmbedding(
            n_neighbors=k, n_components=d, reg=REG, eigen_solver="arpack", tol=1e-12, max_iter=10000,
            method="standard", random_state=0,
        ).fit(points)
        np.save(target / "embedding.npy", lle.embedding_, allow_pickle=False)
        w = barycenter_kneighbors_graph(points, n_neighbors=k, reg=REG)
        i_w = scipy.sparse.eye(points.shape[0], format="csr") - w
        m = (i_w.T @ i_w).tocsc()
        v0 = rng.uniform(-1, 1, points.shape[0])
        values = np.sort(eigsh(m, k=d + 2, sigma=0.0, tol=1e-14, maxiter=100000, v0=v0, return_eigenvectors=False))
        np.save(target / "eigenvalues.npy", values[1:], allow_pickle=False)
        (target / "params.json").write_text(json.dumps({"k": k, "reg": REG, "d": d, "points": len(points)}) + "\n")
        print(f"{name}: {len(points)} points, eigenvalues {values[1:]}")


def check(out: pathlib.Path, committed: pathlib.Path) -> int:
    status = 0
    for name, *_ in CASES:
        new_values = np.load(out / name / "eigenvalues.npy")
        old_values = np.load(committed / name / "eigenvalues.npy")
        rel = np.abs(new_values - old_values) / np.abs(old_values)
        angle = principal_angle(np.load(out / name / "embedding.npy"), np.load(committed / name / "embedding.npy"))
        same_points = np.array_equal(np.load(out / name / "points.npy"), np.load(committed / name / "points.npy"))
        ok = same_points and rel.max() < 1e-5 and angle < 1e-5
        print(f"{name}: eigenvalue drift {rel.max():.1e}, embedding angle {angle:.1e}, points identical: {same_points}: {'ok' if ok else 'DRIFT'}")
        status |= not ok
    return status


if __name__ == "__main__":
    out = pathlib.Path(sys.argv[1])
    root = pathlib.Path(__file__).resolve().parent.parent
    make(root, out)
    if "--check" in sys.argv:
        sys.exit(check(out, pathlib.Path(sys.argv[sys.argv.index("--check") + 1])))
