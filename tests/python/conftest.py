import numpy as np
import pytest

import deltaquad as dq


@pytest.fixture(scope="session")
def geom() -> dq.DeltaGeometry:
    return dq.DeltaGeometry()


def _random_reachable(g: dq.DeltaGeometry, n: int, seed: int) -> np.ndarray:
    """Seeded random reachable platform points, sampled in a box and filtered by the core."""
    rng = np.random.default_rng(seed)
    out = []
    while sum(len(o) for o in out) < n:
        p = rng.uniform([-0.15, -0.15, -0.30], [0.15, 0.15, -0.05], size=(4 * n, 3))
        out.append(p[dq.delta.reachability(g, p) == 0])
    return np.concatenate(out)[:n]


@pytest.fixture(scope="session")
def reachable_points(geom) -> np.ndarray:
    return _random_reachable(geom, 5000, seed=20171213)
