"""An independent numpy evaluation of the delta-SPH scheme's equations (the module text of
``taichi_sph.core.schemes.delta_sph``), written from the equations with brute-force pair
loops over all particles and no code of the package: the walls' extrapolated state, each
fluid particle's acceleration and its density rate. With obstacles, a pair interacts only in
sight of each other: no obstacle segment between them, and an obstacle's wall particle only
from the side of the face it backs (``face``: from the particle to that face)."""

import numpy as np

SIGMA = 7.0 / (4.0 * np.pi)
ETA = 0.1  # viscous softening, in smoothing lengths


def wendland(r, h):
    """``W`` and ``F = W' / r`` of the 2D Wendland C2 function, support 2h."""
    q = r / h
    s = np.clip(1.0 - 0.5 * q, 0.0, None)
    w = SIGMA / h**2 * s**4 * (2.0 * q + 1.0)
    f = -5.0 * SIGMA / h**4 * s**3
    return np.where(q < 2.0, w, 0.0), np.where(q < 2.0, f, 0.0)


def crossing(p, q, a, b):
    """Whether the segment ``a b`` crosses the lines ``p`` (M, 2) to ``q`` (M, 2) inside both."""

    def side(u, v, w):
        return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (
            w[..., 0] - u[..., 0]
        )

    return (side(a, b, p) * side(a, b, q) < 0) & (side(p, q, a) * side(p, q, b) < 0)


def in_sight(p, q, obstacles, boxes=True):
    """Mask (M,): nothing of ``obstacles`` (segments (K, 2, 2), box flags (K,); each segment
    stretched by 1e-4 of its length past its ends) between ``p`` (M, 2) and ``q``; without
    ``boxes`` the faces of boxes are looked through."""
    p, q = np.broadcast_arrays(p, q)
    seen = np.ones(q.shape[:-1], dtype=bool)
    if obstacles is None:
        return seen
    segments, box = obstacles
    for (a, b), is_box in zip(segments, box, strict=True):
        if boxes or not is_box:
            slack = 1e-4 * (b - a)
            seen &= ~crossing(p, q, a - slack, b + slack)
    return seen


def sees_walls(xf, xw, face, obstacles):
    """Mask of the pairs of fluid particles ``xf`` and walls ``xw`` (broadcast together, each
    (..., 2)) in which the fluid particle sees the wall particle: a tank wall's (``face``
    zero) if no segment is between, an obstacle's from its face's side."""
    xf, xw, face = np.broadcast_arrays(xf, xw, face)
    if obstacles is None:
        return np.ones(xf.shape[:-1], dtype=bool)
    point = xw + 1.001 * face
    has_face = np.any(face != 0, axis=-1)
    front = np.sum((xf - point) * face, axis=-1) > 0
    tank = in_sight(xf, xw, obstacles, boxes=False)
    return np.where(has_face, front & in_sight(xf, point, obstacles), tank)


def wall_normals(xw, face, box):
    """Unit normals into the fluid: along an obstacle's particle's face vector, else back
    into the tank ``box`` (``(lower, upper)``; diagonal past a corner), else none."""
    way = np.where(np.any(face != 0, axis=1)[:, None], face, np.clip(xw, *box) - xw)
    length = np.linalg.norm(way, axis=1)
    return way / np.where(length > 0, length, 1.0)[:, None]


def wall_states(xf, vf, rhof, pf, groupf, xw, rho0, c0, g, h, no_slip, face, box, obstacles=None):
    """Each wall particle's pressure, density and velocity from the fluid (Adami et al.): the
    fluid's Shepard velocity reversed (no slip) or mirrored in the wall (free slip)."""
    pw, rhow, vw = np.zeros(len(xw)), np.full(len(xw), rho0[0]), np.zeros((len(xw), 2))
    normals = wall_normals(xw, face, box)
    for w in range(len(xw)):
        d = xw[w] - xf
        W, _ = wendland(np.linalg.norm(d, axis=1), h)
        if obstacles is not None:
            W = np.where(sees_walls(xf, xw[w], face[w], obstacles), W, 0.0)
        total = W.sum()
        if total > 0:
            pw[w] = np.sum((pf + rhof * (d @ g)) * W) / total
            rho_ref = np.sum(rho0[groupf] * W) / total
            c2 = np.sum(c0[groupf] ** 2 * W) / total
            rhow[w] = rho_ref + pw[w] / c2
            shepard = (vf * W[:, None]).sum(axis=0) / total
            n = normals[w]
            vw[w] = -shepard if no_slip else shepard - 2.0 * (shepard @ n) * n
    return pw, rhow, vw


def rates(state, params):
    """Accelerations (N, 2) and density rates (N,) of the fluid particles.

    ``state``: fluid ``x, v, rho, group`` and walls ``xw``; ``params``: ``mass, rho0, c0, mu``
    per group, ``g, h, dx, alpha, delta, no_slip``, the tank's ``box`` ``(lower, upper)``,
    ``renormalised`` (the diffusion's ``psi`` from renormalised density gradients), ``cut``
    (with it, only in the pairs where either particle's ``div r``, ``state["div"]``, is below
    ``cut``) and, for the hydrostatic subtraction, ``subtract, rho_h, lid``."""
    x, v, rho, grp = state["x"], state["v"], state["rho"], state["group"]
    m, rho0, c0, mu = params["mass"], params["rho0"], params["c0"], params["mu"]
    g, h, dx = np.asarray(params["g"]), params["h"], params["dx"]
    p = c0[grp] ** 2 * (rho - rho0[grp])
    xw = state["xw"]
    face, obstacles = state.get("face", np.zeros_like(xw)), params.get("obstacles")
    box = params["box"]
    pw, rhow, vw = wall_states(
        x, v, rho, p, grp, xw, rho0, c0, g, h, params["no_slip"], face, box, obstacles
    )
    n = len(x)
    X = np.concatenate([x, xw])
    V = np.concatenate([v, vw])
    RHO = np.concatenate([rho, rhow])
    P = np.concatenate([p, pw])
    VOL = np.concatenate([m[grp] / rho, np.full(len(xw), dx * dx)])
    wall = np.arange(len(X)) >= n
    bg = np.zeros(len(X))  # the subtracted hydrostatic pressure, rho_h g . (x - x_lid)
    if params.get("subtract"):
        bg = params["rho_h"] * ((X - [0.0, params["lid"]]) @ g)  # grad p_h = rho_h g
    neighbours = []
    for i in range(n):
        d = x[i] - X
        r2 = np.sum(d * d, axis=1)
        r = np.sqrt(r2)
        _, F = wendland(r, h)
        near = (r < 2 * h) & (np.arange(len(X)) != i)
        if obstacles is not None:
            near[:n] &= in_sight(x[i], x, obstacles)
            near[n:] &= sees_walls(x[i], xw, face, obstacles)
        neighbours.append((d, r2, F, near))
    G = np.zeros((n, 2))  # renormalised density gradients
    if params.get("renormalised"):
        for i, (d, _, F, near) in enumerate(neighbours):
            use = near & ~wall & (np.concatenate([grp, np.full(len(xw), -1)]) == grp[i])
            k = np.nonzero(use)[0]
            slope = ((RHO[k] - rho[i]) * VOL[k] * F[k]) @ d[k]
            L = np.einsum("k,ka,kb->ab", -F[k] * VOL[k], d[k], d[k])
            if np.linalg.det(L) > 0.1:
                G[i] = np.linalg.solve(L, slope)
    acc = np.zeros((n, 2))
    drho = np.zeros(n)
    div = np.array([-np.sum(VOL[near] * F[near] * r2[near]) for _, r2, F, near in neighbours])
    for i, (d, r2, F, near) in enumerate(neighbours):
        s = np.zeros(2)
        for j in np.nonzero(near)[0]:
            grad = F[j] * d[j]
            s += -(p[i] - bg[i] + P[j] - bg[j]) * VOL[j] * grad
            vij = v[i] - V[j]  # a wall's: its mirrored velocity
            soft = r2[j] + (ETA * h) ** 2
            gj = grp[j] if not wall[j] else grp[i]
            mu_ij = mu[grp[i]] + (mu[gj] if not wall[j] else mu[0])
            s += VOL[j] * mu_ij * F[j] * r2[j] / soft * vij
            art = params["alpha"] * h * c0[grp[i]] * rho0[grp[i]]
            s += VOL[j] * art * (vij @ d[j]) / soft * grad
            # density rate: a wall's own velocity is zero
            vij = v[i] - (0.0 if wall[j] else v[j])
            own = not wall[j] and grp[j] == grp[i]
            rho_j = RHO[j] if own or len(m) == 1 else rho[i]  # several liquids: by volume
            drho[i] += F[j] * rho_j * VOL[j] * (vij @ d[j])
            if not wall[j] and grp[j] == grp[i]:
                renormalised = params.get("renormalised")
                if renormalised and params.get("cut") is not None:  # only in cut supports
                    renormalised = min(state["div"][i], state["div"][j]) < params["cut"]
                if renormalised:  # less the linear part of the field
                    psi = 2.0 * (rho[i] - rho[j]) - (G[i] + G[j]) @ d[j]
                else:  # less the hydrostatic difference
                    hydro = rho0[grp[i]] / c0[grp[i]] ** 2 * (g @ d[j])
                    psi = 2.0 * ((rho[i] - rho[j]) - hydro)
                drho[i] += F[j] * params["delta"] * h * c0[grp[i]] * VOL[j] * psi
        acc[i] = s / rho[i] + g * (1.0 - params["rho_h"] / rho[i] if params.get("subtract") else 1)
    return {"a": acc, "drho": drho, "p": p, "pw": pw, "rhow": rhow, "vw": vw, "div": div}


KARMAN, LOG_LAW_B, Y_PLUS_MATCH = 0.41, 5.2, 11.06  # the smooth wall's law (Pope 2000, 7.1)


def friction_velocity(U, y, nu):
    """``u*`` solving ``U = u* f(y u* / nu)``, ``f(y+) = y+`` below ``Y_PLUS_MATCH`` and
    ``ln(y+) / KARMAN + LOG_LAW_B`` above, by bisection (``u* f`` rises with ``u*``)."""
    lo, hi = 0.0, 2.0 * max(U, np.sqrt(nu * U / y))
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        plus = y * mid / nu
        f = plus if plus < Y_PLUS_MATCH else np.log(plus) / KARMAN + LOG_LAW_B
        lo, hi = (mid, hi) if mid * f < U else (lo, mid)
    return 0.5 * (lo + hi)


def wall_shear(x, v, lower, upper, h, dx, nu, walls=("floor", "lid", "left", "right")):
    """Acceleration (N, 2) of particles at ``x`` moving at ``v`` (of kinematic viscosities
    ``nu``, (N,)) from the stress ``u*^2`` of the box's ``walls``, spread over the ``2 h``
    next to each by ``w(y) = 3 (1 - y / 2h)^2 / 2h``, against the velocity along the wall;
    ``y`` at least ``dx / 2`` in the law."""
    support = 2.0 * h
    out = np.zeros_like(x)
    sides = {  # wall: (axis across it, distance of each particle)
        "floor": (1, x[:, 1] - lower[1]),
        "lid": (1, upper[1] - x[:, 1]),
        "left": (0, x[:, 0] - lower[0]),
        "right": (0, upper[0] - x[:, 0]),
    }
    for name in walls:
        axis, y = sides[name]
        along = 1 - axis
        for i in np.nonzero((y < support) & (v[:, along] != 0))[0]:
            U = abs(v[i, along])
            u = friction_velocity(U, max(y[i], 0.5 * dx), nu[i])
            weight = 3.0 * (1.0 - max(y[i], 0.0) / support) ** 2 / support
            out[i, along] -= u * u * weight * np.sign(v[i, along])
    return out


def face_shear(x, v, obstacles, h, dx, nu, sight=True):
    """Acceleration (N, 2) from the stress of the obstacles' faces (``obstacles``: segments
    (K, 2, 2), box flags (K,)), as :func:`wall_shear` does for the box's walls: each face's
    stress at the particle's distance from the face's line, along it, where the particle's
    foot on that line lies within the face and the particle sees it (the foot lifted 1e-3 of
    the distance towards the particle; without ``sight``, whether or not it does)."""
    support = 2.0 * h
    out = np.zeros_like(x)
    for a, b in obstacles[0]:
        t = (b - a) / np.linalg.norm(b - a)
        n = np.array([-t[1], t[0]])
        along = (x - a) @ t
        y = np.abs((x - a) @ n)
        foot = a + along[:, None] * t
        seen = in_sight(x, foot + 1e-3 * (x - foot), obstacles) | (not sight)
        u_t = v @ t
        inside = (along >= 0) & (along <= np.linalg.norm(b - a)) & (y < support)
        for i in np.nonzero(inside & seen & (u_t != 0))[0]:
            u = friction_velocity(abs(u_t[i]), max(y[i], 0.5 * dx), nu[i])
            out[i] -= u * u * 3.0 * (1.0 - y[i] / support) ** 2 / support * np.sign(u_t[i]) * t
    return out
