"""Levenberg-Marquardt on a sparse Jacobian with a robust (soft L1) loss, by reweighted normal
equations solved with a sparse direct factorisation.

Why not ``scipy.optimize.least_squares``: on the ``smooth`` problem (about 1,000 unknowns, 3,000
residuals) its trust-region methods with LSMR crept for 40-60 evaluations (0.3-1.5 s a trial)
before the trust region grew enough; the normal equations here are small and sparse, SuperLU
solves them in about a millisecond, and the classic LM schedule converges in 5-15 iterations.
Deterministic: the same input gives the same floating-point operations.

The loss is scipy's ``soft_l1``: rho(z) = 2 (sqrt(1 + z) - 1) with z = (r / f)^2, minimised by
iteratively reweighted least squares (weight 1 / sqrt(1 + z) per residual, the usual IRLS form).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import diags
from scipy.sparse.linalg import spsolve


@dataclass(frozen=True)
class Fit:
    x: np.ndarray
    cost: float  # sum of rho over the residuals, at x
    iterations: int
    converged: bool


def robust_cost(r: np.ndarray, scale: float) -> float:
    z = (r / scale) ** 2
    return float(scale * scale * np.sum(2.0 * (np.sqrt(1.0 + z) - 1.0)))


def solve(residuals, jacobian, x0: np.ndarray, scale: float, max_iterations: int = 30,
          tolerance: float = 1e-8) -> Fit:
    """Minimise sum rho(residuals(x)); ``jacobian(x)`` returns a scipy sparse matrix."""
    x = np.array(x0, dtype=float)
    r = residuals(x)
    cost = robust_cost(r, scale)
    damping = 1e-3
    for iteration in range(1, max_iterations + 1):
        j = jacobian(x)
        weight = 1.0 / np.sqrt(1.0 + (r / scale) ** 2)
        jw = diags(weight) @ j
        normal = (j.T @ jw).tocsc()
        gradient = jw.T @ r
        diagonal = np.maximum(normal.diagonal(), 1e-12)
        while True:
            step = spsolve(normal + diags(damping * diagonal, format="csc"), -gradient, permc_spec="MMD_AT_PLUS_A")
            trial = x + step
            r_trial = residuals(trial)
            cost_trial = robust_cost(r_trial, scale)
            if cost_trial <= cost:
                break
            damping *= 4.0
            if damping > 1e12:
                return Fit(x, cost, iteration, False)
        decrease = cost - cost_trial
        x, r, cost = trial, r_trial, cost_trial
        damping = max(damping / 3.0, 1e-9)
        if decrease <= tolerance * max(cost, 1e-30) or np.max(np.abs(step)) < 1e-10:
            return Fit(x, cost, iteration, True)
    return Fit(x, cost, max_iterations, False)
