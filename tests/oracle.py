"""Independent all-pairs numpy evaluation of the method's equations, in float64."""

from __future__ import annotations

import numpy as np


def pair_geometry(x: np.ndarray, h: float):
    """All-pairs ``x_ij = x_i - x_j`` (N, N, 2), ``r`` (N, N) and the mask ``r < h``."""
    x_ij = x[:, None, :] - x[None, :, :]
    r = np.sqrt(np.sum(x_ij**2, axis=-1))
    return x_ij, r, r < h


def density(x: np.ndarray, mass: np.ndarray, h: float) -> np.ndarray:
    """``rho_i = 4 / (pi h^8) sum_j m_j (h^2 - r_ij^2)^3`` over ``r_ij < h``, self included."""
    _, r, near = pair_geometry(x, h)
    terms = np.where(near, (h * h - r * r) ** 3, 0.0) * mass[None, :]
    return 4.0 / (np.pi * h**8) * terms.sum(axis=1)


def acceleration(x, v, rho, mass, rho0, k, mu, h, g):
    """The method's ``a_i = (1/rho_i) sum_j f_ij + g``, written term by term::

        f_ij = m_j / (pi h^4 rho_j) (1 - q) [15 (p_i + p_j) (1 - q) / q x_ij - 40 mu_ij v_ij]

    with per-particle ``rho0``, ``k``, ``mu`` (N,), ``p = k (rho - rho0)``, ``mu_ij`` the mean.
    Returns the accelerations (N, 2) and, per particle, ``sum_j |f_ij| / rho_i`` (the scale of
    the sum, for relative errors).
    """
    x_ij, r, near = pair_geometry(x, h)
    np.fill_diagonal(near, False)
    q = np.where(near, r / h, 1.0)
    p = k * (rho - rho0)
    p_sum = p[:, None] + p[None, :]
    mu_ij = 0.5 * (mu[:, None] + mu[None, :])
    v_ij = v[:, None, :] - v[None, :, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        push = np.where(
            (near & (r > 0))[..., None],
            15.0 * p_sum[..., None] * ((1 - q) / q)[..., None] * x_ij,
            0.0,
        )
    bracket = push - 40.0 * mu_ij[..., None] * v_ij
    coef = np.where(near, mass[None, :] / (np.pi * h**4 * rho[None, :]) * (1 - q), 0.0)
    f = coef[..., None] * bracket
    a = f.sum(axis=1) / rho[:, None] + np.asarray(g)[None, :]
    scale = np.linalg.norm(f, axis=-1).sum(axis=1) / rho + np.linalg.norm(g)
    return a, scale


def neighbour_sets(x: np.ndarray, h: float) -> list[set[int]]:
    """For each particle the set of ``j`` (itself included) with ``r_ij < h``."""
    _, _, near = pair_geometry(x, h)
    return [set(np.flatnonzero(row).tolist()) for row in near]
