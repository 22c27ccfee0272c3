"""Golden values of scikit-learn's clustering indices for the Rust tests (tests/tests/eval.rs).

Writes OUT/indices.json: a list of cases, each a pair of label arrays (`pred`, `groups`) drawn
with a fixed seed (sizes from 2 to 5000, from 1 to 12 labels, some with -1 entries in `pred`
for unassigned voxels and in `groups` for clutter) and scikit-learn's `adjusted_rand_score` and
`normalized_mutual_info_score` (arithmetic normalisation) over the voxels whose group is not
negative, as protseg-eval defines them.

With --check FILE, also compares against FILE (the committed goldens) and fails when a value
drifts beyond 1e-12.

Usage: python scripts/make_eval_goldens.py OUT [--check fixtures/eval/indices.json]
"""

import json
import pathlib
import sys

import numpy as np
from sklearn.metrics import adjusted_rand_score, normalized_mutual_info_score


def cases():
    rng = np.random.default_rng(2026)
    out = []
    for size in [2, 3, 10, 57, 400, 5000]:
        for n_pred, n_groups in [(1, 1), (1, 4), (4, 1), (3, 3), (7, 5), (12, 12)]:
            groups = rng.integers(0, n_groups, size)
            # Correlated predictions: a noisy relabelling of the groups.
            pred = (groups * 7 + 3) % max(n_pred, 1)
            noise = rng.random(size) < 0.3
            pred[noise] = rng.integers(0, n_pred, noise.sum())
            if size >= 10:
                pred[rng.random(size) < 0.05] = -1
                groups[rng.random(size) < 0.05] = -1
            keep = groups >= 0
            if not keep.any():
                continue
            out.append(
                {
                    "pred": pred.tolist(),
                    "groups": groups.tolist(),
                    "ari": float(adjusted_rand_score(groups[keep], pred[keep])),
                    "nmi": float(normalized_mutual_info_score(groups[keep], pred[keep])),
                }
            )
    return out


def main():
    out = pathlib.Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    data = cases()
    (out / "indices.json").write_text(json.dumps(data, separators=(",", ":")) + "\n")
    if "--check" in sys.argv:
        committed = json.loads(pathlib.Path(sys.argv[sys.argv.index("--check") + 1]).read_text())
        if len(committed) != len(data):
            print(f"{len(data)} cases against {len(committed)} committed")
            sys.exit(1)
        worst = 0.0
        for a, b in zip(data, committed):
            if a["pred"] != b["pred"] or a["groups"] != b["groups"]:
                print("the drawn labels differ from the committed ones")
                sys.exit(1)
            worst = max(worst, abs(a["ari"] - b["ari"]), abs(a["nmi"] - b["nmi"]))
        print(f"{len(data)} cases, largest drift {worst:.1e}")
        if worst > 1e-12:
            sys.exit(1)


if __name__ == "__main__":
    main()
