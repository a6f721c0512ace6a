"""The soft-L1 solve the cone and torus refits share (houghcore.detectors._axial_fit)."""

import numpy as np
from scipy.optimize import least_squares

from houghcore.detectors._axial_fit import soft_l1_lm


def _problem(seed=0):
    """A linear model with 20 % gross outliers: the soft-L1 cost is convex in ``x``, so its
    minimiser is unique and any solver that converges must land on it."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(400, 5))
    x_true = rng.normal(size=5)
    b = A @ x_true + 1e-3 * rng.normal(size=400)
    bad = rng.random(400) < 0.2
    b[bad] += rng.normal(scale=5.0, size=bad.sum())
    return A, b, x_true


def test_the_minimiser_is_scipys_soft_l1_minimiser():
    A, b, _ = _problem()
    x0 = np.zeros(5)
    fs = 0.01
    ref = least_squares(lambda x: A @ x - b, x0, jac=lambda x: A, loss="soft_l1", f_scale=fs, xtol=1e-14, ftol=1e-14)
    got = soft_l1_lm(lambda x: A @ x - b, lambda x: A, x0, fs, max_nfev=200, tol=1e-14)
    assert np.linalg.norm(got - ref.x) < 1e-6 * np.linalg.norm(ref.x)


def test_outliers_do_not_pull_the_fit():
    A, b, x_true = _problem(1)
    got = soft_l1_lm(lambda x: A @ x - b, lambda x: A, np.zeros(5), 1e-3, max_nfev=200)
    plain = np.linalg.lstsq(A, b, rcond=None)[0]
    assert np.linalg.norm(got - x_true) < 1e-3 < np.linalg.norm(plain - x_true)


def test_the_evaluations_are_capped():
    A, b, _ = _problem(2)
    calls = []

    def fun(x):
        calls.append(1)
        return A @ x - b

    soft_l1_lm(fun, lambda x: A, np.zeros(5), 1e-6, max_nfev=7, tol=0.0)
    assert len(calls) == 7
