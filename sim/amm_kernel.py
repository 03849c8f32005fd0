"""Hot path of the assumed-modes chain: mass matrix and forces from precomputed modal integrals.

Pure functions of the state and of the model's arrays, written once in numpy style so that
numba compiles them (``backend="numba"``, ~microseconds a call) and the same source runs
as plain numpy (``.py_func``, for the benchmark and for debugging).

Kinematics (per link i, in its own frame: origin at its inboard joint, x along its
undeformed axis, rotating at Omega_i = theta_1' + ... + theta_i')::

    p(x) = (x + u(x), w(x)),   w = phi(x) . eta,   u = -1/2 eta^T G(x) eta (stiffening only)

with ``G_jk(x) = int_0^x phi_j' phi_k'`` (second-order foreshortening of an axially rigid
link).  A material point's velocity in frame components is ``Gamma(x) zeta`` with
``Gamma = [I_2, J p, P]``, ``P = dp/deta`` and ``zeta = (V, Omega, eta')``, V the origin
velocity; its acceleration is ``Gamma(x) (A, Omega', eta'') + gamma(x)`` with
``gamma = -Omega^2 p + 2 Omega J P eta' + (-eta'^T G eta', 0)``.  Kane's / Lagrange's
equations then read ``sum_i Z_i^T (Mlink_i (Z_i q'' + z_i) + g_i) = Q`` with
``Mlink = int rho Gamma^T Gamma`` and ``g = int rho Gamma^T gamma`` (exact for these
kinematics: no small-angle or small-rate approximation), and ``zeta_i = Z_i q'``,
``(A_i, Omega_i', eta_i'') = Z_i q'' + z_i`` built joint by joint.  Gravity enters as an
acceleration ``-g`` of the ground pin.

Array layout (n links, stacked along the first axis and zero-padded to the largest N: a
padded mode has no inertia and maps to no coordinate, so the padding changes nothing):
``lin[i] = (m, s1 = int rho x, s2 = int rho x^2, L)``; ``alpha``, ``hmom``, ``phiL`` (n, N);
``Mphi`` (n, N, N) = int rho phi phi^T; and for stiffening ``Gbar = int rho G``,
``Gx = int rho x G``, ``GL = G(L)`` (n, N, N), ``Gp[i, l, j*N+k] = int rho phi_l G_jk`` (n, N, N^2),
``GG[i, j*N+k, a*N+b] = int rho G_ja G_kb`` (n, N^2, N^2).
Coordinates ``q = [theta_1, eta_1 (N_1), theta_2, eta_2 (N_2), ...]``; ``off[i]`` is the index
of theta_{i+1} in q and ``off[n]`` the size of q.
"""
from __future__ import annotations

import numpy as np

try:  # numba is a dependency; the guard only keeps the module importable while it installs
    import numba
    _njit = numba.njit(cache=True, nogil=True)
except ImportError:  # pragma: no cover
    numba = None

    def _njit(f):
        f.py_func = f
        return f


@_njit
def _link_terms(i, eta, etad, Om, stiff, lin, alpha, hmom, phiL, Mphi,
                Gbar, Gx, GL, Gp, GG):
    """Link invariants at a state: Mlink (3+N)^2, g (3+N), Gamma(L) (2, 3+N), gamma(L) (2)."""
    N = eta.size
    k = 3 + N
    m, s1, s2, L = lin[i, 0], lin[i, 1], lin[i, 2], lin[i, 3]
    al, hm, pl, Mp = alpha[i], hmom[i], phiL[i], Mphi[i]
    Mpe = Mp @ eta
    Mped = Mp @ etad
    ae = al @ eta
    aed = al @ etad
    wL = pl @ eta
    wLd = pl @ etad
    Om2 = Om * Om

    Ml = np.zeros((k, k))
    g = np.zeros(k)
    Ml[0, 0] = m
    Ml[1, 1] = m
    Ml[0, 2] = -ae
    Ml[1, 2] = s1
    Ml[1, 3:] = al
    Ml[2, 2] = s2 + eta @ Mpe
    Ml[2, 3:] = hm
    Ml[3:, 3:] = Mp
    g[0] = -Om2 * s1 - 2.0 * Om * aed
    g[1] = -Om2 * ae
    g[2] = 2.0 * Om * (eta @ Mped)
    g[3:] = -Om2 * Mpe
    GamL = np.zeros((2, k))
    GamL[0, 0] = 1.0
    GamL[1, 1] = 1.0
    GamL[0, 2] = -wL
    GamL[1, 2] = L
    GamL[1, 3:] = pl
    gamL = np.zeros(2)
    gamL[0] = -Om2 * L - 2.0 * Om * wLd
    gamL[1] = -Om2 * wL

    if stiff:
        # second-order foreshortening u = -1/2 eta^T G(x) eta and all that it brings
        ee = np.outer(eta, eta).ravel()
        ed = np.outer(eta, etad).ravel()
        Gbe = Gbar[i] @ eta
        Gxe = Gx[i] @ eta
        GLe = GL[i] @ eta
        Iu = -0.5 * (eta @ Gbe)
        uL = -0.5 * (eta @ GLe)
        Gpi = Gp[i]
        pe = Gpi @ ee                                  # int rho phi_l eta^T G eta
        T1 = (eta @ Gpi).reshape((N, N))               # int rho w G
        T1d = (etad @ Gpi).reshape((N, N))             # int rho w' G
        GGe = (GG[i] @ ee).reshape((N, N))             # int rho (G eta)(G eta)^T
        Q2 = (GG[i] @ ed).reshape((N, N))              # int rho (G eta)(G eta')^T
        GGee = GGe @ eta
        Ml[1, 2] += Iu
        Ml[0, 3:] = -Gbe
        Ml[2, 2] += -(eta @ Gxe) + 0.25 * (eta @ GGee)
        Ml[2, 3:] += T1 @ eta - 0.5 * pe
        Ml[3:, 3:] += GGe
        g[0] += -Om2 * Iu - etad @ (Gbar[i] @ etad)
        g[1] += -2.0 * Om * (Gbe @ etad)
        g[2] += 2.0 * Om * (-(Gxe @ etad) + 0.5 * (GGee @ etad)) + etad @ (T1 @ etad)
        g[3:] += (Om2 * (Gxe - 0.5 * GGee) - 2.0 * Om * (Gpi @ ed)
                  + 2.0 * Om * (T1d @ eta) + Q2 @ etad)
        GamL[0, 3:] = -GLe
        GamL[1, 2] += uL
        gamL[0] += -Om2 * uL - etad @ (GL[i] @ etad)
        gamL[1] += -2.0 * Om * (GLe @ etad)

    # symmetric completion of the first three rows
    for r in range(3):
        for c in range(r + 1, k):
            Ml[c, r] = Ml[r, c]
    return Ml, g, GamL, gamL


@_njit
def mass_force(q, qd, Qext, off, stiff, grav, tip_mass, lin, alpha, hmom, phiL, Mphi,
               Gbar, Gx, GL, Gp, GG):
    """``M(q)`` and ``f = Qext - (inertial velocity terms) + gravity`` of the chain.

    ``Qext`` (nq,) holds every other generalized force (elastic, damping, joint torques),
    assembled by the caller; ``grav`` is the gravity vector (2,) in the ground frame.
    """
    n = lin.shape[0]
    N = alpha.shape[1]
    nq = q.size
    M = np.zeros((nq, nq))
    f = Qext.copy()
    Om = 0.0
    ang = 0.0
    Zp = np.zeros((2, nq))   # next origin's velocity map, frame of the previous link
    zp = np.zeros(2)         # next origin's velocity-dependent acceleration, same frame
    Wp = np.zeros(nq)        # previous link's Omega row
    for i in range(n):
        it = off[i]
        ie = it + 1
        Ni = off[i + 1] - ie
        th = q[it]
        Om += qd[it]
        ang += th
        eta = np.zeros(N)
        etad = np.zeros(N)
        eta[:Ni] = q[ie:ie + Ni]
        etad[:Ni] = qd[ie:ie + Ni]
        k = 3 + N
        Z = np.zeros((k, nq))
        z = np.zeros(k)
        c = np.cos(th)
        s = np.sin(th)
        if i == 0:
            # the ground pin does not move; gravity is an acceleration -g of the ground
            ca = np.cos(ang)
            sa = np.sin(ang)
            z[0] = -(ca * grav[0] + sa * grav[1])
            z[1] = -(-sa * grav[0] + ca * grav[1])
        else:
            Z[0] = c * Zp[0] + s * Zp[1]
            Z[1] = -s * Zp[0] + c * Zp[1]
            z[0] = c * zp[0] + s * zp[1]
            z[1] = -s * zp[0] + c * zp[1]
            Z[2] = Wp
        Z[2, it] += 1.0
        for j in range(Ni):
            Z[3 + j, ie + j] = 1.0
        Ml, g, GamL, gamL = _link_terms(i, eta, etad, Om, stiff, lin, alpha, hmom, phiL,
                                        Mphi, Gbar, Gx, GL, Gp, GG)
        if i == n - 1 and tip_mass > 0.0:
            Ml += tip_mass * (GamL.T @ GamL)
            g += tip_mass * (GamL.T @ gamL)
        M += Z.T @ (Ml @ Z)
        f -= Z.T @ (Ml @ z + g)
        Zp = GamL @ Z
        zp = GamL @ z + gamL
        Wp = Z[2].copy()
    return M, f


@_njit
def accel(q, qd, Qext, off, stiff, grav, tip_mass, lin, alpha, hmom, phiL, Mphi,
          Gbar, Gx, GL, Gp, GG):
    """``q'' = M^-1 f`` (one compiled call: assembly and solve)."""
    M, f = mass_force(q, qd, Qext, off, stiff, grav, tip_mass, lin, alpha, hmom, phiL, Mphi,
                      Gbar, Gx, GL, Gp, GG)
    return np.linalg.solve(M, f)


@_njit
def frames(q, off, stiff, lin, alpha, phiL, GL):
    """Ground positions of the joints and the tip (n+1, 2) and absolute link angles (n,)."""
    n = lin.shape[0]
    N = alpha.shape[1]
    pos = np.zeros((n + 1, 2))
    angles = np.zeros(n)
    ang = 0.0
    for i in range(n):
        it = off[i]
        eta = np.zeros(N)
        eta[:off[i + 1] - it - 1] = q[it + 1:off[i + 1]]
        ang += q[it]
        angles[i] = ang
        px = lin[i, 3]
        if stiff:
            px -= 0.5 * (eta @ (GL[i] @ eta))
        py = phiL[i] @ eta
        ca = np.cos(ang)
        sa = np.sin(ang)
        pos[i + 1, 0] = pos[i, 0] + ca * px - sa * py
        pos[i + 1, 1] = pos[i, 1] + sa * px + ca * py
    return pos, angles
