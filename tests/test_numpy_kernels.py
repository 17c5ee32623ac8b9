"""numpy kernels that stand in for scipy on the default render's path (so a render need
not import scipy.spatial or scipy.sparse): they give scipy's answers exactly."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from stylekit.geometry.polyline import close_pairs
from stylekit.geometry.sorting import byte_ranks, lex_ranks
from stylekit.geometry.topology import component_roots, take_rows

DATA = Path(__file__).parent / "data"


@pytest.mark.parametrize("n, r, extent", [(2000, 1.0, 200.0), (5000, 3.0, 200.0),
                                          (300, 0.0, 200.0), (1000, 50.0, 200.0),
                                          (500, 1e-9, 1e4), (1, 1.0, 1.0), (0, 1.0, 1.0)])
def test_close_pairs_are_kdtree_query_pairs(n, r, extent):
    rng = np.random.default_rng(n)
    p = rng.uniform(0, extent, (n, 2))
    p[::7] = np.round(p[::7])  # exact duplicates and points exactly r apart
    p = np.r_[p, p[:20]]
    want = cKDTree(p).query_pairs(r, output_type="ndarray").reshape(-1, 2)
    want = want[np.lexsort((want[:, 1], want[:, 0]))]
    assert np.array_equal(close_pairs(p, r), want)


def test_close_pairs_skip_non_finite_points():
    p = np.array([[0.0, 0.0], [np.nan, 0.0], [0.5, 0.0], [np.inf, np.inf]])
    assert close_pairs(p, 1.0).tolist() == [[0, 2]]


@pytest.mark.parametrize("n, m", [(10, 5), (1000, 900), (100_000, 60_000), (3, 0)])
def test_component_roots_match_connected_components(n, m):
    rng = np.random.default_rng(m)
    u, v = rng.integers(0, n, m), rng.integers(0, n, m)
    _, label = connected_components(sp.coo_matrix((np.ones(m, bool), (u, v)), shape=(n, n)),
                                    directed=False)
    roots = component_roots(n, u, v)
    # the same components, numbered alike (by their lowest node), each rooted at it
    assert np.array_equal(np.unique(roots, return_inverse=True)[1].ravel(), label)
    assert np.all(roots[roots] == roots) and np.all(roots <= np.arange(n))


def test_component_roots_of_a_long_path():
    n = 5000
    u = np.arange(n - 1)[::-1]
    assert np.all(component_roots(n, u, u + 1) == 0)


def test_default_render_imports_no_scipy_spatial_or_sparse():
    # fandisk: creases and chains with free ends to snap (the demo scene is made with
    # trimesh, which imports scipy.spatial itself)
    code = (f"import sys, stylekit; assert stylekit.render({str(DATA / 'fandisk.off')!r}).svg;"
            "print(sorted(m for m in ('scipy.spatial', 'scipy.sparse') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"


def test_lex_ranks_are_unique_rows_inverse():
    rng = np.random.default_rng(3)
    a = rng.integers(0, 5, 5000) + (np.int64(1) << 62) * rng.integers(0, 2, 5000)
    b = rng.integers(0, 3, 5000)
    want = np.unique(np.stack([a, b], axis=1), axis=0, return_inverse=True)[1].ravel()
    assert np.array_equal(lex_ranks([a, b])[0], want)


def test_byte_ranks_are_the_void_sort_of_the_bytes():
    rng = np.random.default_rng(4)
    p = rng.normal(size=(3000, 3))
    p[::5] = p[1::5]  # repeated rows
    p[::11, 0] = -0.0  # -0.0 and 0.0 have different bytes
    p[1::11, 0] = 0.0
    key = p.view(np.dtype((np.void, 24))).ravel()
    want = np.unique(key, return_inverse=True)[1].ravel()
    assert np.array_equal(byte_ranks(p), want)


@pytest.mark.parametrize("shape", [(1000, 3), (500, 3, 3), (10, 2), (0, 3)])
def test_take_rows_is_a_row_gather(shape):
    rng = np.random.default_rng(5)
    a = rng.normal(size=shape)
    idx = rng.integers(0, max(len(a), 1), 700) if len(a) else np.zeros(0, np.int64)
    assert np.array_equal(take_rows(a, idx), a[idx])
