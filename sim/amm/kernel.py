"""Hot path of the assumed-modes chain: mass matrix and forces from precomputed modal integrals.

Pure functions of the state and of the model's arrays.  The entry points (``mass_force``,
``frames``, ``potential``, ``monitors``; ``accel`` is two compiled calls) are written in numpy
style so that numba compiles them (``backend="numba"``, a few microseconds a call, less inside a compiled loop)
and the same source runs as Python (``.py_func``, ``backend="numpy"``, for the benchmark and
for debugging).  The per-link helpers they call (``_link_terms``, ``_project``) are compiled
under either backend and spell their small products as loops: at these sizes (vectors of N,
matrices of 3 + N) a BLAS call and its result array cost more than the arithmetic.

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

from flexchain.sim.amm.linalg import njit_cached, solve_into


@njit_cached
def _mv(A, x):
    """``A @ x`` by loops: at the kernel's sizes a BLAS call costs more than its arithmetic."""
    out = np.zeros(A.shape[0])
    for r in range(A.shape[0]):
        s = 0.0
        for c in range(x.size):
            s += A[r, c] * x[c]
        out[r] = s
    return out


@njit_cached
def _vm(x, A):
    """``x @ A`` by loops."""
    out = np.zeros(A.shape[1])
    for r in range(x.size):
        xr = x[r]
        for c in range(A.shape[1]):
            out[c] += xr * A[r, c]
    return out


@njit_cached
def _dot(x, y):
    """``x @ y`` by a loop."""
    s = 0.0
    for r in range(x.size):
        s += x[r] * y[r]
    return s


@njit_cached
def internal_forces(q, qd, K, D, damped):
    """``-K q - D q'`` by loops (a BLAS call costs more than a 12 x 12 product)."""
    n = q.size
    Qe = np.empty(n)
    for r in range(n):
        s = 0.0
        for c in range(n):
            s -= K[r, c] * q[c]
        if damped:
            for c in range(n):
                s -= D[r, c] * qd[c]
        Qe[r] = s
    return Qe


@njit_cached
def damping_power(qd, D):
    """``-q'^T D q'``, the power of the damping forces, by loops."""
    n = qd.size
    s = 0.0
    for r in range(n):
        for c in range(n):
            s -= qd[r] * D[r, c] * qd[c]
    return s


@njit_cached
def _stiff_terms(i, eta, etad, Om, Gbar, Gx, GL, Gp, GG, Ml, g, GamL, gamL):
    """Add what the second-order foreshortening ``u = -1/2 eta^T G(x) eta`` brings to the
    link invariants of :func:`_link_terms`.  Spelled as loops: array expressions and BLAS
    calls here cost most of the kernel's compile time and nothing at run time."""
    N = eta.size
    Om2 = Om * Om
    Gb, Gxi, GLi, Gpi, GGi = Gbar[i], Gx[i], GL[i], Gp[i], GG[i]
    Gbe = _mv(Gb, eta)
    Gxe = _mv(Gxi, eta)
    GLe = _mv(GLi, eta)
    Iu = -0.5 * _dot(eta, Gbe)
    uL = -0.5 * _dot(eta, GLe)
    pe = np.zeros(N)        # int rho phi_l eta^T G eta
    Gpe = np.zeros(N)       # int rho phi_l eta^T G eta'
    T1 = np.zeros((N, N))   # int rho w G
    T1d = np.zeros((N, N))  # int rho w' G
    GGe = np.zeros((N, N))  # int rho (G eta)(G eta)^T
    Q2 = np.zeros((N, N))   # int rho (G eta)(G eta')^T
    for j in range(N):
        for kk in range(N):
            c = j * N + kk
            ee = eta[j] * eta[kk]
            ed = eta[j] * etad[kk]
            for l in range(N):
                pe[l] += Gpi[l, c] * ee
                Gpe[l] += Gpi[l, c] * ed
                T1[j, kk] += eta[l] * Gpi[l, c]
                T1d[j, kk] += etad[l] * Gpi[l, c]
            for a in range(N):
                for b in range(N):
                    gg = GGi[a * N + b, c]
                    GGe[a, b] += gg * ee
                    Q2[a, b] += gg * ed
    GGee = _mv(GGe, eta)
    T1e = _mv(T1, eta)
    T1de = _mv(T1d, eta)
    Q2ed = _mv(Q2, etad)
    Ml[1, 2] += Iu
    Ml[2, 2] += -_dot(eta, Gxe) + 0.25 * _dot(eta, GGee)
    for r in range(N):
        Ml[0, 3 + r] = -Gbe[r]
        Ml[2, 3 + r] += T1e[r] - 0.5 * pe[r]
        for c in range(N):
            Ml[3 + r, 3 + c] += GGe[r, c]
        g[3 + r] += (Om2 * (Gxe[r] - 0.5 * GGee[r]) - 2.0 * Om * Gpe[r]
                     + 2.0 * Om * T1de[r] + Q2ed[r])
        GamL[0, 3 + r] = -GLe[r]
    g[0] += -Om2 * Iu - _dot(etad, _mv(Gb, etad))
    g[1] += -2.0 * Om * _dot(Gbe, etad)
    g[2] += 2.0 * Om * (-_dot(Gxe, etad) + 0.5 * _dot(GGee, etad)) + _dot(etad, _mv(T1, etad))
    GamL[1, 2] += uL
    gamL[0] += -Om2 * uL - _dot(etad, _mv(GLi, etad))
    gamL[1] += -2.0 * Om * _dot(GLe, etad)


@njit_cached
def _link_terms(i, eta, etad, Om, stiff, lin, alpha, hmom, phiL, Mphi,
                Gbar, Gx, GL, Gp, GG, Ml, g, GamL, gamL):
    """Link invariants at a state, written into the buffers ``Ml`` (3+N)^2, ``g`` (3+N),
    ``Gamma(L)`` (2, 3+N) and ``gamma(L)`` (2) (one set reused for every link: at these
    sizes an allocation costs as much as the arithmetic it holds)."""
    N = eta.size
    k = 3 + N
    m, s1, s2, L = lin[i, 0], lin[i, 1], lin[i, 2], lin[i, 3]
    al, hm, pl, Mp = alpha[i], hmom[i], phiL[i], Mphi[i]
    Ml[:, :] = 0.0
    GamL[:, :] = 0.0
    ae = aed = wL = wLd = eMe = eMed = 0.0
    for r in range(N):
        ae += al[r] * eta[r]
        aed += al[r] * etad[r]
        wL += pl[r] * eta[r]
        wLd += pl[r] * etad[r]
    Om2 = Om * Om
    for r in range(N):
        se = 0.0
        sd = 0.0
        for c in range(N):
            se += Mp[r, c] * eta[c]
            sd += Mp[r, c] * etad[c]
            Ml[3 + r, 3 + c] = Mp[r, c]
        eMe += eta[r] * se
        eMed += eta[r] * sd
        g[3 + r] = -Om2 * se
        Ml[1, 3 + r] = al[r]
        Ml[2, 3 + r] = hm[r]
        GamL[1, 3 + r] = pl[r]
    Ml[0, 0] = m
    Ml[1, 1] = m
    Ml[0, 2] = -ae
    Ml[1, 2] = s1
    Ml[2, 2] = s2 + eMe
    g[0] = -Om2 * s1 - 2.0 * Om * aed
    g[1] = -Om2 * ae
    g[2] = 2.0 * Om * eMed
    GamL[0, 0] = 1.0
    GamL[1, 1] = 1.0
    GamL[0, 2] = -wL
    GamL[1, 2] = L
    gamL[0] = -Om2 * L - 2.0 * Om * wLd
    gamL[1] = -Om2 * wL

    if stiff:
        _stiff_terms(i, eta, etad, Om, Gbar, Gx, GL, Gp, GG, Ml, g, GamL, gamL)

    # symmetric completion of the first three rows
    for r in range(3):
        for c in range(r + 1, k):
            Ml[c, r] = Ml[r, c]


@njit_cached
def _project(M, f, Zr, zr, ie, Ni, na, Ml, g, GamL, gamL, W, v, Zn, zn):
    """Add one link to the chain: ``M += Z^T Ml Z``, ``f -= Z^T (Ml z + g)``; write the next
    origin's map ``(GamL Z, GamL z + gamL)`` into ``Zn, zn``.

    ``Z = [Zr; E]``, ``z = [zr; 0]``: the rigid rows ``Zr`` (3, nq) (origin acceleration and
    Omega'), and the link's elastic rows ``E``, the identity onto its ``Ni`` modal coordinates
    from index ``ie`` (padded modes map to none).  Only the first ``na`` coordinates move the
    link; the loops use that structure instead of dense products.  ``W`` (3+N, nq) and ``v``
    (3+N) are scratch.
    """
    k = Ml.shape[0]
    nq = Zr.shape[1]
    for a in range(k):                         # W = Ml Z
        for q in range(na):
            W[a, q] = Ml[a, 0] * Zr[0, q] + Ml[a, 1] * Zr[1, q] + Ml[a, 2] * Zr[2, q]
        for j in range(Ni):
            W[a, ie + j] += Ml[a, 3 + j]
    for p in range(na):
        for q in range(p, na):
            s = Zr[0, p] * W[0, q] + Zr[1, p] * W[1, q] + Zr[2, p] * W[2, q]
            if ie <= p < ie + Ni:
                s += W[3 + p - ie, q]
            M[p, q] += s
            if q != p:
                M[q, p] += s                   # Ml is symmetric, so is Z^T Ml Z
    for a in range(k):                         # v = Ml z + g
        v[a] = Ml[a, 0] * zr[0] + Ml[a, 1] * zr[1] + Ml[a, 2] * zr[2] + g[a]
    for p in range(na):
        f[p] -= Zr[0, p] * v[0] + Zr[1, p] * v[1] + Zr[2, p] * v[2]
    for j in range(Ni):
        f[ie + j] -= v[3 + j]
    for r in range(2):
        for q in range(nq):
            Zn[r, q] = 0.0
        for q in range(na):
            Zn[r, q] = GamL[r, 0] * Zr[0, q] + GamL[r, 1] * Zr[1, q] + GamL[r, 2] * Zr[2, q]
        for j in range(Ni):
            Zn[r, ie + j] += GamL[r, 3 + j]
        zn[r] = GamL[r, 0] * zr[0] + GamL[r, 1] * zr[1] + GamL[r, 2] * zr[2] + gamL[r]


@njit_cached
def mass_force(q, qd, Qext, off, stiff, grav, tip_mass, lin, alpha, hmom, phiL, Mphi,
               Gbar, Gx, GL, Gp, GG):
    """``M(q)`` and ``f = Qext - (inertial velocity terms) + gravity`` of the chain.

    ``Qext`` (nq,) holds every other generalized force (elastic, damping, joint torques),
    assembled by the caller; ``grav`` is the gravity vector (2,) in the ground frame.
    """
    n = lin.shape[0]
    N = alpha.shape[1]
    nq = q.size
    k = 3 + N
    M = np.zeros((nq, nq))
    f = Qext.copy()
    # scratch reused link after link
    Zr = np.zeros((3, nq))   # rigid rows of Z; the elastic rows are the identity on eta_i
    zr = np.zeros(3)
    Zp = np.zeros((2, nq))   # next origin's velocity map, frame of the previous link
    zp = np.zeros(2)         # next origin's velocity-dependent acceleration, same frame
    eta = np.zeros(N)
    etad = np.zeros(N)
    Ml = np.empty((k, k))
    g = np.empty(k)
    GamL = np.empty((2, k))
    gamL = np.empty(2)
    W = np.zeros((k, nq))
    v = np.empty(k)
    Om = 0.0
    ang = 0.0
    for i in range(n):
        it = off[i]
        ie = it + 1
        Ni = off[i + 1] - ie
        th = q[it]
        Om += qd[it]
        ang += th
        for j in range(Ni):
            eta[j] = q[ie + j]
            etad[j] = qd[ie + j]
        c = np.cos(th)
        s = np.sin(th)
        if i == 0:
            # the ground pin does not move; gravity is an acceleration -g of the ground
            ca = np.cos(ang)
            sa = np.sin(ang)
            zr[0] = -(ca * grav[0] + sa * grav[1])
            zr[1] = -(-sa * grav[0] + ca * grav[1])
        else:
            # rigid rows from the previous link's tip map; the Omega row Zr[2] carries over
            for p in range(nq):
                Zr[0, p] = c * Zp[0, p] + s * Zp[1, p]
                Zr[1, p] = -s * Zp[0, p] + c * Zp[1, p]
            zr[0] = c * zp[0] + s * zp[1]
            zr[1] = -s * zp[0] + c * zp[1]
        Zr[2, it] += 1.0
        _link_terms(i, eta[:N], etad[:N], Om, stiff, lin, alpha, hmom, phiL, Mphi, Gbar, Gx,
                    GL, Gp, GG, Ml, g, GamL, gamL)
        if i == n - 1 and tip_mass > 0.0:
            for a in range(k):
                g[a] += tip_mass * (GamL[0, a] * gamL[0] + GamL[1, a] * gamL[1])
                for b in range(k):
                    Ml[a, b] += tip_mass * (GamL[0, a] * GamL[0, b] + GamL[1, a] * GamL[1, b])
        _project(M, f, Zr, zr, ie, Ni, off[i + 1], Ml, g, GamL, gamL, W, v, Zp, zp)
        for j in range(Ni):      # a shorter next link sees zero padding
            eta[j] = 0.0
            etad[j] = 0.0
    return M, f


def accel(q, qd, Qext, off, stiff, grav, tip_mass, lin, alpha, hmom, phiL, Mphi,
          Gbar, Gx, GL, Gp, GG):
    """``q'' = M^-1 f``: the compiled :func:`mass_force` and an in-place solve
    (``LinAlgError`` for a non-finite or singular mass matrix, as numpy's solve).

    Two compiled calls from Python rather than one compiled function: a compiled caller of
    :func:`mass_force` costs a re-optimization of the whole kernel at its first compilation,
    and the compiled loops never call this (they assemble and solve themselves).
    """
    M, f = mass_force(q, qd, Qext, off, stiff, grav, tip_mass, lin, alpha, hmom, phiL, Mphi,
                      Gbar, Gx, GL, Gp, GG)
    solve_into(M, f)
    return f


accel.py_func = accel  # the same under either backend (model.py picks ``.py_func``)


@njit_cached
def _link_eta(q, off, i, eta):
    """``eta <- `` link ``i``'s modal coordinates, zero-padded."""
    it = off[i]
    Ni = off[i + 1] - it - 1
    for j in range(eta.size):
        eta[j] = q[it + 1 + j] if j < Ni else 0.0


@njit_cached
def frames(q, off, stiff, lin, alpha, phiL, GL):
    """Ground positions of the joints and the tip (n+1, 2) and absolute link angles (n,)."""
    n = lin.shape[0]
    N = alpha.shape[1]
    pos = np.zeros((n + 1, 2))
    angles = np.zeros(n)
    ang = 0.0
    eta = np.zeros(N)
    for i in range(n):
        it = off[i]
        _link_eta(q, off, i, eta)
        ang += q[it]
        angles[i] = ang
        px = lin[i, 3]
        if stiff:
            px -= 0.5 * _dot(eta, _mv(GL[i], eta))
        py = _dot(phiL[i], eta)
        ca = np.cos(ang)
        sa = np.sin(ang)
        pos[i + 1, 0] = pos[i, 0] + ca * px - sa * py
        pos[i + 1, 1] = pos[i, 1] + sa * px + ca * py
    return pos, angles


@njit_cached
def potential(q, K, off, stiff, grav, tip_mass, lin, alpha, hmom, phiL, Mphi,
              Gbar, Gx, GL, Gp, GG):
    """Elastic energy ``q^T K q / 2`` plus the potential of gravity (zero for mass at the
    ground pin): each link's first moment of mass, foreshortened with stiffening, and the
    payload at the tip."""
    V = 0.5 * _dot(q, _mv(K, q))
    if grav[0] == 0.0 and grav[1] == 0.0:
        return V
    n = lin.shape[0]
    N = alpha.shape[1]
    pos, ang = frames(q, off, stiff, lin, alpha, phiL, GL)
    eta = np.zeros(N)
    for i in range(n):
        _link_eta(q, off, i, eta)
        sx = lin[i, 1]
        if stiff:
            sx -= 0.5 * _dot(eta, _mv(Gbar[i], eta))
        sy = _dot(alpha[i], eta)
        c = np.cos(ang[i])
        s = np.sin(ang[i])
        V -= (grav[0] * (lin[i, 0] * pos[i, 0] + c * sx - s * sy)
              + grav[1] * (lin[i, 0] * pos[i, 1] + s * sx + c * sy))
    V -= tip_mass * (grav[0] * pos[n, 0] + grav[1] * pos[n, 1])
    return V


@njit_cached
def monitors(Q, QD, K, off, stiff, grav, tip_mass, lin, alpha, hmom, phiL, Mphi,
             Gbar, Gx, GL, Gp, GG):
    """Energy T + V, angular momentum about the pin ``(M q')_1`` and the tip position at
    each of the sampled states ``Q, QD`` (nt, nq) -> (nt,), (nt,), (nt, 2)."""
    nt, nq = Q.shape
    energy = np.empty(nt)
    momentum = np.empty(nt)
    tip = np.empty((nt, 2))
    zero = np.zeros(nq)
    q = np.empty(nq)
    qd = np.empty(nq)
    n = lin.shape[0]
    for k in range(nt):
        for i in range(nq):
            q[i] = Q[k, i]
            qd[i] = QD[k, i]
        # M does not depend on the rates: the force part of this call is not needed
        M, _ = mass_force(q, zero, zero, off, stiff, grav, tip_mass, lin, alpha, hmom, phiL,
                          Mphi, Gbar, Gx, GL, Gp, GG)
        Mqd = _mv(M, qd)
        energy[k] = 0.5 * _dot(qd, Mqd) + potential(q, K, off, stiff, grav, tip_mass, lin, alpha,
                                                 hmom, phiL, Mphi, Gbar, Gx, GL, Gp, GG)
        momentum[k] = Mqd[0]
        pos = frames(q, off, stiff, lin, alpha, phiL, GL)[0]
        tip[k, 0] = pos[n, 0]
        tip[k, 1] = pos[n, 1]
    return energy, momentum, tip
