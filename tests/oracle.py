"""Independent all-pairs numpy evaluation of the method's equations, in float64."""

from __future__ import annotations

import numpy as np


def pair_geometry(x: np.ndarray, h: float):
    """All-pairs ``x_ij = x_i - x_j`` (N, N, 2), ``r`` (N, N) and the mask ``r < h``."""
    x_ij = x[:, None, :] - x[None, :, :]
    r = np.sqrt(np.sum(x_ij**2, axis=-1))
    return x_ij, r, r < h


def density(x: np.ndarray, mass: np.ndarray, h: float, number_density=False) -> np.ndarray:
    """``rho_i = 4 / (pi h^8) sum_j m_j (h^2 - r_ij^2)^3`` over ``r_ij < h``, self included;
    with ``number_density`` (several liquids) ``rho_i = m_i 4 / (pi h^8) sum_j (h^2 - r_ij^2)^3``.
    """
    _, r, near = pair_geometry(x, h)
    terms = np.where(near, (h * h - r * r) ** 3, 0.0)
    if number_density:
        return mass * 4.0 / (np.pi * h**8) * terms.sum(axis=1)
    return 4.0 / (np.pi * h**8) * (terms * mass[None, :]).sum(axis=1)


def mixed_viscosity(mu: np.ndarray, harmonic: bool) -> np.ndarray:
    """``mu_ij`` (N, N): the harmonic mean ``2 mu_i mu_j / (mu_i + mu_j)`` (0 if both are 0)
    or the arithmetic mean."""
    if not harmonic:
        return 0.5 * (mu[:, None] + mu[None, :])
    total = mu[:, None] + mu[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(total > 0, 2.0 * mu[:, None] * mu[None, :] / total, 0.0)


def acceleration(x, v, rho, mass, rho0, k, mu, h, g, harmonic=False):
    """The method's ``a_i = (1/rho_i) sum_j f_ij + g``, written term by term::

        f_ij = m_j / (pi h^4 rho_j) (1 - q) [15 (p_i + p_j) (1 - q) / q x_ij - 40 mu_ij v_ij]

    with per-particle ``rho0``, ``k``, ``mu`` (N,), ``p = k (rho - rho0)``, ``mu_ij`` the
    arithmetic or (``harmonic``) harmonic mean (:func:`mixed_viscosity`).
    Returns the accelerations (N, 2) and, per particle, ``sum_j |f_ij| / rho_i`` (the scale of
    the sum, for relative errors).
    """
    x_ij, r, near = pair_geometry(x, h)
    np.fill_diagonal(near, False)
    q = np.where(near, r / h, 1.0)
    p = k * (rho - rho0)
    p_sum = p[:, None] + p[None, :]
    mu_ij = mixed_viscosity(mu, harmonic)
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


def mirror_images(x, v, lower, upper):
    """Images of every particle across each box wall and each corner, with mirrored
    velocities: positions (8N, 2), velocities (8N, 2) and the index of each original (8N,)."""
    xs, vs, idx = [], [], []
    n = len(x)
    for fx in (None, 0, 1):
        for fy in (None, 0, 1):
            if fx is None and fy is None:
                continue
            xi, vi = x.copy(), v.copy()
            for axis, side in ((0, fx), (1, fy)):
                if side is None:
                    continue
                wall = (lower, upper)[side][axis]
                xi[:, axis] = 2 * wall - xi[:, axis]
                vi[:, axis] = -vi[:, axis]
            xs.append(xi)
            vs.append(vi)
            idx.append(np.arange(n))
    return np.concatenate(xs), np.concatenate(vs), np.concatenate(idx)


def density_with_ghosts(x, mass, h, lower, upper):
    """The density with every wall image counted as a particle of the same mass."""
    gx, _, gi = mirror_images(x, np.zeros_like(x), lower, upper)
    d = x[:, None, :] - np.concatenate([x, gx])[None, :, :]
    r2 = np.sum(d * d, axis=-1)
    m = np.concatenate([mass, mass[gi]])
    terms = np.where(r2 < h * h, (h * h - r2) ** 3, 0.0) * m[None, :]
    return 4.0 / (np.pi * h**8) * terms.sum(axis=1)


def acceleration_with_ghosts(x, v, rho, mass, rho0, k, mu, h, g, lower, upper):
    """The method's acceleration with wall images as extra neighbours carrying the density,
    pressure, mass and viscosity of their originals and mirrored velocities."""
    n = len(x)
    gx, gv, gi = mirror_images(x, v, lower, upper)
    src_x, src_v = np.concatenate([x, gx]), np.concatenate([v, gv])
    src = np.concatenate([np.arange(n), gi])
    x_ij = x[:, None, :] - src_x[None, :, :]
    r = np.linalg.norm(x_ij, axis=-1)
    near = r < h
    near[np.arange(n), np.arange(n)] = False  # not the particle itself
    q = np.where(near, r / h, 1.0)
    p = k * (rho - rho0)
    p_sum = p[:, None] + p[src][None, :]
    mu_ij = 0.5 * (mu[:, None] + mu[src][None, :])
    v_ij = v[:, None, :] - src_v[None, :, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        push = np.where(
            (near & (r > 0))[..., None],
            15.0 * p_sum[..., None] * ((1 - q) / q)[..., None] * x_ij,
            0.0,
        )
    coef = np.where(near, mass[src][None, :] / (np.pi * h**4 * rho[src][None, :]) * (1 - q), 0.0)
    f = coef[..., None] * (push - 40.0 * mu_ij[..., None] * v_ij)
    a = f.sum(axis=1) / rho[:, None] + np.asarray(g)[None, :]
    scale = np.linalg.norm(f, axis=-1).sum(axis=1) / rho + np.linalg.norm(g)
    return a, scale
