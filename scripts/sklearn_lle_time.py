"""Times scikit-learn's LocallyLinearEmbedding (k = 15, d = 3, ARPACK) on a (N, 3) .npy frame.

Prints the seconds of `fit` on stdout. Used by `cargo xtask bench` for the ratio.
"""

import sys
import time

import numpy as np
from sklearn.manifold import LocallyLinearEmbedding

points = np.load(sys.argv[1])
lle = LocallyLinearEmbedding(n_neighbors=15, n_components=3, eigen_solver="arpack", method="standard", random_state=0)
start = time.perf_counter()
lle.fit(points)
print(f"{time.perf_counter() - start:.3f}")
