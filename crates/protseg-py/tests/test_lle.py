"""protseg.LocallyLinearEmbedding against scikit-learn's, computed in the same run, and
against the committed golden files (fixtures/lle, written by scripts/make_lle_goldens.py)."""

import json

import numpy as np
import pytest
from sklearn.manifold import LocallyLinearEmbedding as SklearnLLE

import protseg
from conftest import FIXTURES

CASES = sorted(p.name for p in (FIXTURES / "lle").iterdir() if p.is_dir())


def principal_angle(a, b):
    qa, _ = np.linalg.qr(a)
    qb, _ = np.linalg.qr(b)
    s = np.linalg.svd(qa.T @ qb, compute_uv=False)
    return float(np.arccos(np.clip(s.min(), -1.0, 1.0)))


@pytest.mark.parametrize("case", CASES)
def test_the_embedding_is_scikit_learns(case):
    folder = FIXTURES / "lle" / case
    points = np.load(folder / "points.npy")
    params = json.loads((folder / "params.json").read_text())
    k, d, reg = params["k"], params["d"], params["reg"]
    ours = protseg.LocallyLinearEmbedding(n_neighbors=k, n_components=d, reg=reg)
    got = ours.fit_transform(points)
    assert got.shape == (len(points), d)
    assert got is ours.embedding_
    reference = SklearnLLE(
        n_neighbors=k, n_components=d, reg=reg, eigen_solver="arpack", method="standard"
    ).fit(points)
    want = reference.embedding_
    # The golden tolerance of the Rust tests: a principal angle of 1e-3 radians between the
    # subspaces; the eigenvalues are distinct here, so each column matches up to its sign.
    assert principal_angle(got, want) < 1e-3
    for j in range(d):
        cosine = abs(got[:, j] @ want[:, j]) / (np.linalg.norm(got[:, j]) * np.linalg.norm(want[:, j]))
        assert cosine > 1 - 1e-6, (j, cosine)
    # Unit-norm columns and the error as scikit-learn defines them.
    np.testing.assert_allclose(np.linalg.norm(got, axis=0), 1.0, rtol=1e-12)
    assert ours.reconstruction_error_ == pytest.approx(reference.reconstruction_error_, rel=1e-4)
    golden = np.load(folder / "embedding.npy")
    assert principal_angle(got, golden) < 1e-3


def test_parameters_follow_scikit_learns_conventions():
    lle = protseg.LocallyLinearEmbedding()
    assert lle.get_params()["n_neighbors"] == 5 and lle.get_params()["n_components"] == 2
    assert lle.set_params(n_neighbors=8) is lle and lle.n_neighbors == 8
    with pytest.raises(ValueError, match="unknown parameter"):
        lle.set_params(neighbours=8)
    with pytest.raises(ValueError, match="only 'standard'"):
        protseg.LocallyLinearEmbedding(method="hessian").fit(np.random.rand(50, 3))
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        protseg.LocallyLinearEmbedding().fit(np.random.rand(50, 4))


def test_degenerate_and_disconnected_points_are_clear():
    line = np.column_stack([np.arange(50.0), np.zeros(50), np.zeros(50)])
    with pytest.raises(ValueError, match="collinear"):
        protseg.LocallyLinearEmbedding(n_neighbors=6, n_components=2).fit(line)
    rng = np.random.default_rng(0)
    two = np.vstack([rng.random((200, 3)), rng.random((30, 3)) + 100.0])
    lle = protseg.LocallyLinearEmbedding(n_neighbors=8, n_components=2).fit(two)
    assert np.isnan(lle.embedding_[200:]).all() and not np.isnan(lle.embedding_[:200]).any()
    assert lle.n_connected_components_ == 2
