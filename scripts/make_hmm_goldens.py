"""Golden values of hmmlearn's Gaussian HMM (diagonal covariances) for the Rust tests
(crates/protseg-action/tests/hmm_golden.rs).

Writes OUT/gaussian_diag.json: sequences drawn with a fixed seed from a known 3-state model
(4 features, lengths 30 to 80), a starting model, and what hmmlearn's `GaussianHMM`
(covariance_type="diag", init_params="", params="stmc", 15 iterations from that start, with no tolerance to stop earlier)
gives: the log-likelihood before each iteration (`monitor_.history`), the final parameters,
the final score of every sequence, and its Viterbi path of the first sequence.

With --check FILE, also compares against FILE (the committed goldens) and fails when a value
drifts beyond 1e-9 relative.

Usage: python scripts/make_hmm_goldens.py OUT [--check fixtures/hmm/gaussian_diag.json]
"""

import json
import pathlib
import sys

import numpy as np
from hmmlearn.hmm import GaussianHMM

ITERATIONS = 15


def data():
    rng = np.random.default_rng(2026)
    states, dim = 3, 4
    means = rng.normal(0.0, 3.0, (states, dim))
    scales = rng.uniform(0.5, 1.5, (states, dim))
    trans = np.array([[0.8, 0.15, 0.05], [0.1, 0.8, 0.1], [0.05, 0.15, 0.8]])
    sequences = []
    for length in [30, 45, 60, 80, 52]:
        s, seq = 0, []
        for _ in range(length):
            seq.append(rng.normal(means[s], scales[s]))
            s = rng.choice(states, p=trans[s])
        sequences.append(np.array(seq))
    start = {
        "start": [0.5, 0.3, 0.2],
        "trans": [[0.6, 0.2, 0.2], [0.2, 0.6, 0.2], [0.2, 0.2, 0.6]],
        "means": (means + rng.normal(0.0, 1.0, means.shape)).tolist(),
        "vars": np.ones((states, dim)).tolist(),
    }
    return sequences, start


def golden():
    sequences, start = data()
    model = GaussianHMM(
        n_components=3, covariance_type="diag", n_iter=ITERATIONS, tol=-np.inf,
        init_params="", params="stmc", implementation="log",
    )
    model.startprob_ = np.array(start["start"])
    model.transmat_ = np.array(start["trans"])
    model.means_ = np.array(start["means"])
    model.covars_ = np.array(start["vars"])
    X = np.concatenate(sequences)
    lengths = [len(s) for s in sequences]
    model.fit(X, lengths)
    _, path = model.decode(sequences[0], algorithm="viterbi")
    return {
        "iterations": ITERATIONS,
        "sequences": [s.tolist() for s in sequences],
        "start_model": start,
        "history": [float(h) for h in model.monitor_.history],
        "model": {
            "start": model.startprob_.tolist(),
            "trans": model.transmat_.tolist(),
            "means": model.means_.tolist(),
            "vars": np.asarray(model.covars_).reshape(3, -1).tolist()
            if model.covars_.ndim == 2 else [np.diag(c).tolist() for c in model.covars_],
        },
        "scores": [float(model.score(s)) for s in sequences],
        "viterbi_first": [int(p) for p in path],
    }


def flat(value):
    if isinstance(value, dict):
        for k in sorted(value):
            yield from ((f"{k}.{p}", v) for p, v in flat(value[k]))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from ((f"[{i}]{p}", v) for p, v in flat(item))
    else:
        yield "", value


def main(argv):
    out = pathlib.Path(argv[1])
    out.mkdir(parents=True, exist_ok=True)
    made = golden()
    (out / "gaussian_diag.json").write_text(json.dumps(made, indent=1) + "\n")
    if "--check" in argv:
        committed = json.loads(pathlib.Path(argv[argv.index("--check") + 1]).read_text())
        worst = 0.0
        for (path, a), (_, b) in zip(flat(made), flat(committed)):
            if isinstance(a, float):
                worst = max(worst, abs(a - b) / max(abs(b), 1e-300))
            elif a != b:
                sys.exit(f"hmm goldens drifted at {path}: {a} against {b}")
        if worst > 1e-9:
            sys.exit(f"hmm goldens drifted: a relative {worst:e}")
        print(f"hmm goldens: within a relative {worst:.1e} of the committed ones")


if __name__ == "__main__":
    main(sys.argv)
