"""Assumed-mode families of one link and their modal integrals.

Only the elastic modes of each family are built: in a chain the rigid rotation of a link is
its joint angle.  Each family is a uniform Euler-Bernoulli beam on ``0 <= x <= L`` with

=================  =====================  ======================  ==========================
family             end x = 0              end x = L               frequency equation (x=bL)
=================  =====================  ======================  ==========================
clamped-free       w = w' = 0             w'' = w''' = 0          1 + cos x cosh x = 0
pinned-free        w = w'' = 0            w'' = w''' = 0          tan x = tanh x
mass-augmented     w = w'' = 0            w'' = 0, point mass m   PF(x) + 2 mu x PP(x) = 0
free-free          w'' = w''' = 0         w'' = w''' = 0          cos x cosh x = 1
=================  =====================  ======================  ==========================

with ``mu = m / (rho L)``, ``PF = sin x cosh x - cos x sinh x`` and ``PP = sin x sinh x``
(``truth.expressions``; at the mass ``EI w''' = -m omega^2 w``).

Roots
-----
Each frequency function is divided by ``cosh x`` (bounded, no overflow) and each root is
bracketed in an interval that provably holds exactly one root, then refined by Brent's method
to ``4 eps`` relative:

* clamped-free, ``cos x + sech x``: root j in ``[(j-1) pi, j pi]``.  The function is
  decreasing on ``(0, pi)``; for ``j >= 2`` a root needs ``|cos x| <= sech pi < 0.087``, where
  ``|sin x| > 0.99`` dominates ``|d sech/dx| <= 1/2``, so the function is monotone there.
* pinned-free and mass-augmented, ``tan x = tanh x / (1 + 2 mu x tanh x) =: g(x)``: root j in
  ``(j pi, (j + 1/2) pi)``.  ``0 < g <= 1`` and ``g' <= sech^2 x < 1 <= sec^2 x`` for ``x > 0``,
  so ``tan x - g`` increases strictly on each branch of tan, is negative on the branch's
  left half and has no root in ``(0, pi/2)``.
* free-free, ``cos x - sech x``: root j in ``[j pi, (j+1) pi]``, the same argument as
  clamped-free; on ``(0, pi]`` ``cos x cosh x`` decreases from 1 (its derivative is ``-PF < 0``)
  so the two zero roots (rigid modes) are the only ones below ``pi``.

The end values of every bracket have opposite, provably non-zero signs, so none is skipped.

Shapes
------
Every shape is written in the basis ``{cos xi, sin xi, exp(-xi), exp(-(lam - xi))}``,
``xi = beta x``: every basis function and every coefficient is O(1), so value and three
derivatives are accurate to round-off for any mode number (the textbook cosh/sinh forms
lose all digits once ``beta L > ~20``).  Shapes are mass-normalised with the augmentation mass
included, ``int rho phi_i phi_j dx + m phi_i(L) phi_j(L) = delta_ij``, so that
``int EI phi_i'' phi_j'' dx = omega_j^2 delta_ij``, and signed so that ``phi_j(L) > 0``.

Modal integrals
---------------
:func:`modal_integrals` integrates by Gauss-Legendre quadrature with enough points to be exact
to round-off for the highest mode (the products oscillate like ``cos 2 beta_N x`` and carry
boundary layers ``exp(-2 beta_N x)``).  A link in a chain is attached at its material root
``x = 0``: the integrals are of the joint-relative shapes ``psi_j = phi_j - phi_j(0)``, which
differ from ``phi_j`` only for the free-free family (the other families vanish at x = 0);
the rigid rotation of the link about its joint supplies the rest of the span.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexchain.truth.chain import Chain, Link
from flexchain.truth.expressions import PF, PP, sech

FAMILIES = ("clamped-free", "pinned-free", "mass-augmented", "free-free")
#: Link 1's family with the base in its root boundary condition (:func:`hub_modes`).
HUB = "hub"
#: Every name a basis spec may hold: the families and ``"hub"``.
BASIS_NAMES = FAMILIES + (HUB,)

# Brent's method tolerance: the smallest scipy's brentq allows, i.e. round-off of beta L.
_RTOL = 4.0 * np.finfo(float).eps
_MAX_ITER = 200


def brent_root(f, xa: float, xb: float, xtol: float = 1e-300, rtol: float = _RTOL,
               max_iter: int = _MAX_ITER) -> float:
    """The root of ``f`` in ``[xa, xb]`` (a sign change) by Brent's method.

    Operation for operation the algorithm of scipy's ``brentq`` (``scipy/optimize/Zeros/
    brentq.c``), which this module used before; in Python so that the linear models do not
    import scipy.optimize (most of a command's start-up).  Same iterates, same result.
    """
    xpre, xcur = float(xa), float(xb)
    xblk = fblk = spre = scur = 0.0
    fpre, fcur = f(xpre), f(xcur)
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur) and fpre != 0 and fcur != 0:
        raise ValueError("brent_root: f must have different signs at the bracket's ends")
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
    for _ in range(max_iter):
        if fpre != 0 and fcur != 0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # interpolate
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # extrapolate
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):  # good short step
                spre, scur = scur, stry
            else:
                spre = scur = sbis
        else:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = f(xcur)
    raise RuntimeError(f"brent_root: no convergence in {max_iter} iterations")


def _check_family(family) -> str:
    if family not in FAMILIES:
        raise ValueError(f"family must be one of {', '.join(FAMILIES)}; got {family!r}")
    return family


def _check_n_modes(n_modes) -> int:
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
        raise ValueError(f"n_modes must be an integer >= 1, got {n_modes!r}")
    return int(n_modes)


def _check_tip_mass(family: str, tip_mass) -> float:
    try:
        m = float(tip_mass)
    except (TypeError, ValueError):
        raise ValueError(f"tip_mass must be a finite number >= 0, got {tip_mass!r}") from None
    if not math.isfinite(m) or m < 0.0:
        raise ValueError(f"tip_mass must be a finite number >= 0, got {tip_mass!r}")
    if m > 0.0 and family != "mass-augmented":
        raise ValueError(f"tip_mass must be 0 for the {family} family (only mass-augmented "
                         f"modes carry a tip mass), got {tip_mass!r}")
    return m


def frequency_function(family: str, x, mass_ratio: float = 0.0):
    """The family's frequency equation at ``x = beta L``, divided by ``cosh x``.

    Parameters
    ----------
    family : str
        One of :data:`FAMILIES`.
    x : array_like
        beta L >= 0.
    mass_ratio : float
        ``mu = m / (rho L)`` of the tip mass (mass-augmented; 0 gives pinned-free).

    Returns
    -------
    ndarray
        Bounded for all x; zero exactly at the family's frequencies (and at x = 0 for the
        families with rigid modes).
    """
    _check_family(family)
    x = np.asarray(x, dtype=float)
    if family == "clamped-free":
        return np.cos(x) + sech(x)
    if family == "free-free":
        return np.cos(x) - sech(x)
    return PF(x, scaled=True) + 2.0 * mass_ratio * x * PP(x, scaled=True)


def _bracket(family: str, j: int) -> tuple[float, float]:
    """The interval holding exactly the j-th (1-based) elastic root; see the module docstring."""
    if family == "clamped-free":
        return (j - 1) * math.pi, j * math.pi
    if family == "free-free":
        return j * math.pi, (j + 1) * math.pi
    return j * math.pi, (j + 0.5) * math.pi


def family_roots(family: str, n_modes: int, mass_ratio: float = 0.0) -> np.ndarray:
    """The first ``n_modes`` elastic roots beta_j L of a family, ascending, to round-off.

    Parameters
    ----------
    family : str
        One of :data:`FAMILIES`.
    n_modes : int
        How many (>= 1).
    mass_ratio : float
        ``mu = m / (rho L)``, the tip mass over the link mass (mass-augmented only).
    """
    _check_family(family)
    n_modes = _check_n_modes(n_modes)
    if mass_ratio < 0.0 or not math.isfinite(mass_ratio):
        raise ValueError(f"mass_ratio must be a finite number >= 0, got {mass_ratio!r}")

    def f(x):
        return float(frequency_function(family, x, mass_ratio))

    lam = np.empty(n_modes)
    for j in range(1, n_modes + 1):
        a, b = _bracket(family, j)
        # Clamped-free j = 1 starts at x = 0 where f = 2; every other end value is nonzero.
        lam[j - 1] = brent_root(f, a, b)
    return lam


def _coefficients(family: str, lam: np.ndarray) -> np.ndarray:
    """Coefficients (N, 4) of each shape on {cos xi, sin xi, exp(-xi), exp(-(lam - xi))}.

    Closed forms of the textbook shapes with cosh/sinh rewritten through E = exp(-lam):
    ``2 sinh lam = e^lam (1 - E^2)`` and so on, so that no coefficient grows with lam.
    """
    E = np.exp(-lam)
    s, c = np.sin(lam), np.cos(lam)
    out = np.zeros((lam.size, 4))
    if family == "clamped-free":
        # cosh xi - cos xi - sigma (sinh xi - sin xi), sigma = (cosh + cos)/(sinh + sin) at lam.
        den = 1.0 - E * E + 2.0 * E * s
        sigma = (1.0 + E * E + 2.0 * E * c) / den
        out[:, 0], out[:, 1] = -1.0, sigma
        out[:, 2] = 0.5 * (1.0 + sigma)
        out[:, 3] = (s - c - E) / den
    elif family == "free-free":
        # cosh xi + cos xi - sigma (sinh xi + sin xi), sigma = (cosh - cos)/(sinh - sin) at lam.
        den = 1.0 - E * E - 2.0 * E * s
        sigma = (1.0 + E * E - 2.0 * E * c) / den
        out[:, 0], out[:, 1] = 1.0, -sigma
        out[:, 2] = 0.5 * (1.0 + sigma)
        out[:, 3] = (c - s - E) / den
    else:
        # pinned at 0 and w''(L) = 0: sin xi + sin(lam) sinh(xi) / sinh(lam).
        d = s / (1.0 - E * E)
        out[:, 1] = 1.0
        out[:, 2] = -d * E
        out[:, 3] = d
    return out


def _basis(lam: np.ndarray, s: np.ndarray, derivative: int) -> tuple[np.ndarray, ...]:
    """d-th xi-derivative of the four basis functions at ``xi = lam s``, each (len(s), N)."""
    X = s[:, None] * lam[None, :]
    cs, sn = np.cos(X), np.sin(X)
    e1 = np.exp(-X)
    e2 = np.exp(-(lam[None, :] - X))
    # d/dxi rotates (cos, sin) -> (-sin, cos); exp(-xi) flips sign; exp(-(lam - xi)) is fixed.
    rot = ((cs, sn), (-sn, cs), (-cs, -sn), (sn, -cs))[derivative]
    return rot[0], rot[1], (-1.0) ** derivative * e1, e2


def _shapes(lam: np.ndarray, coef: np.ndarray, s: np.ndarray, derivative: int) -> np.ndarray:
    """sum_k coef_jk basis_k^(d)(lam_j s), times lam_j^d: the d-th derivative in s."""
    parts = _basis(lam, s, derivative)
    out = sum(coef[None, :, k] * parts[k] for k in range(4))
    return out * lam[None, :] ** derivative


def gauss_legendre(length: float, n_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on ``[0, length]``."""
    t, w = np.polynomial.legendre.leggauss(int(n_points))
    return 0.5 * length * (t + 1.0), 0.5 * length * w


def quadrature_points(lam_max: float) -> int:
    """Gauss points that integrate products of shapes up to ``beta L = lam_max`` to round-off.

    A product oscillates like ``cos(2 lam s)`` on ``s in [0, 1]`` and ``n`` points integrate
    polynomials of degree ``2n - 1`` exactly.  Measured for every family at N = 10, 30, 60: the
    modal integrals reach round-off once ``n > ~0.75 lam_max + 15``; ``lam_max + 40`` spares
    about a quarter of the modes plus 25 points.
    """
    return int(math.ceil(lam_max)) + 40


@dataclass(frozen=True)
class LinkModes:
    """The first N elastic modes of one link in one family.

    Attributes
    ----------
    family : str
        One of :data:`FAMILIES`.
    link : Link
    tip_mass : float
        Augmentation point mass at x = L (0 unless mass-augmented).
    lam : ndarray (N,)
        beta_j L, ascending.
    omega : ndarray (N,)
        The family's own natural frequencies (rad/s), ``lam^2 sqrt(EI / (rho L^4))``.
    coef : ndarray (N, 4)
        Mass-normalised coefficients on ``{cos xi, sin xi, exp(-xi), exp(-(lam - xi))}``.
    root_stiffness, root_inertia : float
        The hub family's root spring k (N m/rad, ``inf`` clamped) and hub inertia J (kg m^2)
        (:func:`hub_modes`); 0 for the other families.
    """

    family: str
    link: Link
    tip_mass: float
    lam: np.ndarray
    omega: np.ndarray
    coef: np.ndarray
    root_stiffness: float = 0.0
    root_inertia: float = 0.0

    @property
    def n_modes(self) -> int:
        return int(self.lam.size)

    @property
    def beta(self) -> np.ndarray:
        """Wavenumbers beta_j = lam_j / L (1/m)."""
        return self.lam / self.link.length

    def eval(self, x, derivative: int = 0) -> np.ndarray:
        """Shapes or their x-derivatives at points ``x`` (m, 0 <= x <= L).

        Parameters
        ----------
        x : array_like
            Points along the link.
        derivative : int
            0..3.

        Returns
        -------
        ndarray (len(x), N)
            ``phi_j^(derivative)(x_k)``.
        """
        if isinstance(derivative, bool) or derivative not in (0, 1, 2, 3):
            raise ValueError(f"derivative must be 0, 1, 2 or 3, got {derivative!r}")
        x = np.atleast_1d(np.asarray(x, dtype=float))
        L = self.link.length
        if x.ndim != 1 or not np.all(np.isfinite(x)) or np.any(x < -1e-12 * L) or \
                np.any(x > L * (1 + 1e-12)):
            raise ValueError(f"x must be a 1-d array of points in [0, L] = [0, {L}]")
        s = np.clip(x / L, 0.0, 1.0)
        return _shapes(self.lam, self.coef, s, derivative) / L ** derivative


def link_modes(family: str, link: Link, n_modes: int, tip_mass: float = 0.0) -> LinkModes:
    """The first ``n_modes`` elastic, mass-normalised modes of ``link`` in ``family``.

    Parameters
    ----------
    family : str
        One of :data:`FAMILIES`.
    link : Link
    n_modes : int
        N >= 1.
    tip_mass : float
        The augmentation point mass at x = L (mass-augmented only; 0 makes the family
        pinned-free).

    Returns
    -------
    LinkModes

    Raises
    ------
    ValueError
        For an unknown family, ``n_modes < 1``, a negative tip mass or a tip mass on a family
        other than mass-augmented.
    """
    family = _check_family(family)
    n_modes = _check_n_modes(n_modes)
    if not isinstance(link, Link):
        raise ValueError(f"link must be a Link, got {type(link).__name__}")
    tip_mass = _check_tip_mass(family, tip_mass)
    lam = family_roots(family, n_modes, tip_mass / link.mass)
    coef = _coefficients(family, lam)
    s, w = gauss_legendre(1.0, quadrature_points(lam[-1]))
    phi = _shapes(lam, coef, s, 0)
    phi_tip = _shapes(lam, coef, np.ones(1), 0)[0]
    norm2 = link.mass * (w @ phi ** 2) + tip_mass * phi_tip ** 2
    coef = coef * (np.sign(phi_tip) / np.sqrt(norm2))[:, None]
    omega = lam ** 2 * math.sqrt(link.EI / (link.rho * link.length ** 4))
    return LinkModes(family=family, link=link, tip_mass=tip_mass, lam=lam, omega=omega,
                     coef=coef)


# -- the hub family: link 1 with the base in its root boundary condition ---------------------
def _scaled_A(x, mu):
    """Clamped root, tip mass: ``(1 + cos x cosh x - mu x PF(x)) / cosh x``."""
    return np.cos(x) + sech(x) - mu * x * PF(x, scaled=True)


def _scaled_B(x, mu):
    """Pinned root, tip mass: ``(PF(x) + 2 mu x PP(x)) / cosh x``."""
    return PF(x, scaled=True) + 2.0 * mu * x * PP(x, scaled=True)


def hub_function(x, stiffness: float, inertia: float, mass_ratio: float = 0.0):
    """The hub family's frequency equation at ``x = beta L``, divided by ``cosh x``.

    ``c(x) A(x) - x B(x)`` with ``c = kappa - j x^4`` the root's dynamic rotational stiffness
    (``kappa = k L / EI``, ``j = J / (rho L^3)``), ``A`` the clamped-mass and ``B`` the
    pinned-mass functions (``A`` alone at ``kappa = inf``).

    Parameters
    ----------
    x : array_like
        beta L >= 0.
    stiffness, inertia : float
        kappa (inf: clamped) and j, nondimensional.
    mass_ratio : float
        ``mu = m / (rho L)`` of the tip mass.
    """
    x = np.asarray(x, dtype=float)
    A = _scaled_A(x, mass_ratio)
    if math.isinf(stiffness):
        return A
    return (stiffness - inertia * x ** 4) * A - x * _scaled_B(x, mass_ratio)


def hub_roots(n_modes: int, stiffness: float, inertia: float,
              mass_ratio: float = 0.0) -> np.ndarray:
    """The first ``n_modes`` elastic roots of the hub family, ascending, to round-off.

    Brackets by Rayleigh's theorems rather than by the function's shape.  The clamped-mass
    roots ``a_j`` (``kappa = inf``) fall monotonically with mu from the clamped-free root
    ``c_j`` (mu = 0) to the clamped-pinned root ``p_{j-1}`` (mu = inf; ``p_0 = 0``, ``p_j`` the
    roots of ``tan x = tanh x``), and these intervals are disjoint (``p_{j-1} < c_j < p_j``,
    ``c_j`` in ``((j - 1) pi, j pi)``, ``p_j`` in ``(j pi, (j + 1/2) pi)``): ``a_j`` is the
    only root in ``[p_{j-1}, c_j]``.  Fixing the root rotation is one constraint on the hub
    system, so its roots interlace, ``r_j <= a_j <= r_{j+1}``, and ``r_j`` is the only root
    in ``[a_{j-1}, a_j]`` (``a_0 = 0``); ``r_1 = 0`` is the rigid rotation when kappa = 0,
    and the elastic roots are then ``r_2, r_3, ...``.  No bracket end is a root
    (``F(a_j) = -a_j B(a_j) != 0``, ``F(0) = 2 kappa``), and the sign change is checked.
    """
    n_modes = _check_n_modes(n_modes)
    mu = float(mass_ratio)
    c = family_roots("clamped-free", n_modes + 1)
    p = np.concatenate([[0.0], family_roots("pinned-free", n_modes)])
    a = c.copy()
    if mu > 0.0:
        for j in range(n_modes + 1):
            fA = lambda x: float(_scaled_A(x, mu))  # noqa: E731
            # A(c_j) = -mu c_j PF(c_j) up to the round-off of cos + sech: a mass so small
            # that it rounds to the wrong sign leaves the root at c_j to round-off
            if fA(c[j]) * fA(p[j]) < 0.0:
                a[j] = brent_root(fA, p[j], c[j])
    if math.isinf(stiffness):
        return a[:n_modes]
    lo = np.concatenate([[0.0], a])

    def f(x):
        return float(hub_function(x, stiffness, inertia, mu))

    first = 1 if stiffness == 0.0 else 0
    out = np.empty(n_modes)
    for j in range(n_modes):
        xa, xb = lo[j + first], a[j + first]
        if f(xa) * f(xb) > 0:  # only a degenerate hub could give a double root: say so
            raise RuntimeError(f"hub_roots: no sign change in [{xa}, {xb}] (root {j + 1})")
        out[j] = brent_root(f, xa, xb)
    return out


def _boundary_row(lam: float, xi: float, d: int) -> np.ndarray:
    """d-th xi-derivative of the four basis functions at xi (one row of a boundary system)."""
    c, s = math.cos(xi), math.sin(xi)
    trig = ((c, s), (-s, c), (-c, -s), (s, -c))[d]
    return np.array([trig[0], trig[1], (-1.0) ** d * math.exp(-xi), math.exp(-(lam - xi))])


def _null_vector(rows) -> np.ndarray:
    """The null vector of four boundary rows, each scaled to unit norm (SVD: to round-off)."""
    R = np.array(rows, dtype=float)
    R /= np.linalg.norm(R, axis=1)[:, None]
    return np.linalg.svd(R)[2][-1]


#: Families of a link whose tip is pinned to ground (``w(L) = w''(L) = 0``), by root.
PINNED_TIP = {"pinned": "pinned-pinned", "clamped": "clamped-pinned"}


def pinned_tip_modes(link: Link, n_modes: int, root: str = "pinned") -> LinkModes:
    """The last link's modes at a pinned outboard end: ``w(L) = w''(L) = 0``.

    ``root="pinned"`` (w = w'' = 0): ``sin(j pi x / L)``, roots ``j pi``; ``root="clamped"``
    (w = w' = 0, one clamped-pinned link): roots of ``tan x = tanh x``, bracketed as
    pinned-free's.  The tip's reaction shear, which every free-tip family lacks, is then in
    each shape, and the tip's pin is a constraint on the other coordinates only.
    """
    if root not in PINNED_TIP:
        raise ValueError(f"root must be one of {', '.join(PINNED_TIP)}, got {root!r}")
    n_modes = _check_n_modes(n_modes)
    if not isinstance(link, Link):
        raise ValueError(f"link must be a Link, got {type(link).__name__}")
    if root == "pinned":
        lam = math.pi * np.arange(1, n_modes + 1)
        coef = np.zeros((n_modes, 4))
        coef[:, 1] = 1.0
    else:
        lam = family_roots("pinned-free", n_modes)
        coef = np.array([_null_vector([_boundary_row(v, 0.0, 0), _boundary_row(v, 0.0, 1),
                                       _boundary_row(v, v, 0), _boundary_row(v, v, 2)])
                         for v in lam])
    s, w = gauss_legendre(1.0, quadrature_points(lam[-1]))
    norm2 = link.mass * (w @ _shapes(lam, coef, s, 0) ** 2)
    slope = _shapes(lam, coef, np.ones(1), 1)[0]
    coef = coef * (np.sign(slope) / np.sqrt(norm2))[:, None]
    omega = lam ** 2 * math.sqrt(link.EI / (link.rho * link.length ** 4))
    return LinkModes(family=PINNED_TIP[root], link=link, tip_mass=0.0, lam=lam, omega=omega,
                     coef=coef)


def _null_coefficients(lam: float, kappa: float, j: float, mu: float) -> np.ndarray:
    """The hub family's shape at root ``lam`` on the four-function basis: the null vector of
    its four boundary rows."""
    if math.isinf(kappa):
        root = _boundary_row(lam, 0.0, 1)
    else:
        root = lam * _boundary_row(lam, 0.0, 2) - (kappa - j * lam ** 4) * _boundary_row(lam, 0.0, 1)
    return _null_vector([_boundary_row(lam, 0.0, 0), root, _boundary_row(lam, lam, 2),
                         _boundary_row(lam, lam, 3) + mu * lam * _boundary_row(lam, lam, 0)])


def hub_modes(link: Link, n_modes: int, stiffness: float = math.inf, inertia: float = 0.0,
              tip_mass: float = 0.0) -> LinkModes:
    """Link 1's modes with the base in the root boundary condition: the hub family.

    ``w(0) = 0``, ``EI w''(0) = (k - J omega^2) w'(0)`` (a hub of inertia J on a spring k to
    ground; ``k = inf`` is the clamped root, ``w'(0) = 0``), ``w''(L) = 0`` and a tip mass m,
    ``EI w'''(L) = -m omega^2 w(L)``.  For one link these are the exact modes of the link on
    its hub; k = J = m = 0 gives pinned-free, k = inf and m = 0 clamped-free.  Normalised with
    the hub and the tip mass, ``int rho phi_i phi_j + m phi_i(L) phi_j(L) + J phi_i'(0)
    phi_j'(0) = delta_ij``, signed ``phi_j(L) > 0``; ``omega`` are the hub system's own
    frequencies.

    Parameters
    ----------
    link : Link
    n_modes : int
    stiffness : float
        k >= 0 (N m/rad), ``inf`` for a clamped root.
    inertia : float
        J >= 0 (kg m^2).
    tip_mass : float
        m >= 0 (kg), the augmentation mass (the mass outboard of link 1).
    """
    n_modes = _check_n_modes(n_modes)
    if not isinstance(link, Link):
        raise ValueError(f"link must be a Link, got {type(link).__name__}")
    for name, v, inf_ok in (("hub stiffness", stiffness, True), ("hub inertia", inertia, False),
                            ("tip_mass", tip_mass, False)):
        if not isinstance(v, (int, float, np.floating)) or math.isnan(v) or v < 0 or \
                (math.isinf(v) and not inf_ok):
            raise ValueError(f"{name} must be a number >= 0{' (inf allowed)' if inf_ok else ''}, "
                             f"got {v!r}")
    L, EI, rho = link.length, link.EI, link.rho
    kappa = float(stiffness) * L / EI
    jj = float(inertia) / (rho * L ** 3)
    mu = float(tip_mass) / link.mass
    lam = hub_roots(n_modes, kappa, jj, mu)
    coef = np.array([_null_coefficients(v, kappa, jj, mu) for v in lam])
    s, w = gauss_legendre(1.0, quadrature_points(lam[-1]))
    phi = _shapes(lam, coef, s, 0)
    phi_tip = _shapes(lam, coef, np.ones(1), 0)[0]
    slope0 = 0.0 if math.isinf(kappa) else _shapes(lam, coef, np.zeros(1), 1)[0] / L
    norm2 = link.mass * (w @ phi ** 2) + tip_mass * phi_tip ** 2 + inertia * slope0 ** 2
    coef = coef * (np.sign(phi_tip) / np.sqrt(norm2))[:, None]
    omega = lam ** 2 * math.sqrt(EI / (rho * L ** 4))
    return LinkModes(family=HUB, link=link, tip_mass=float(tip_mass), lam=lam, omega=omega,
                     coef=coef, root_stiffness=float(stiffness), root_inertia=float(inertia))


def joint_shapes(modes: LinkModes, x, derivative: int = 0) -> np.ndarray:
    """Shapes relative to the link's joint, ``psi_j = phi_j - phi_j(0)``, or their derivatives.

    A chain attaches each link's material root to its joint (``w(0) = 0`` in the link's
    frame); only free-free shapes have ``phi_j(0) != 0``, and removing that rigid offset keeps
    the span admissible (the joint rotation supplies the rigid rotation).  The other families
    vanish at x = 0 up to round-off, which the subtraction makes exact.
    """
    out = modes.eval(x, derivative)
    if derivative == 0:
        out = out - modes.eval(np.zeros(1), 0)
    return out


@dataclass(frozen=True)
class ModalIntegrals:
    """Integrals of one link's joint-relative shapes ``psi_j`` (see :func:`joint_shapes`).

    The augmentation mass of a mass-augmented family is *not* included: in a chain the
    outboard mass is represented by the outboard links themselves.  For every family but
    free-free, ``psi_j = phi_j``, so ``m + tip_mass * outer(tip, tip)`` is the identity and
    ``k = diag(omega^2)``.

    Attributes
    ----------
    modes : LinkModes
    mass, first_moment, inertia : float
        Rigid properties about the joint: ``rho L``, ``rho L^2 / 2``, ``rho L^3 / 3``.
    root : ndarray (N,)
        ``phi_j(0)``, the offset removed (zero unless free-free).
    alpha : ndarray (N,)
        ``int rho psi_j dx`` (linear momentum coefficients, paper eq 42).
    h : ndarray (N,)
        ``int rho x psi_j dx`` (angular momentum coefficients, eq 43).
    m : ndarray (N, N)
        ``int rho psi_i psi_j dx`` (modal mass, eq 44).
    k : ndarray (N, N)
        ``int EI psi_i'' psi_j'' dx`` (modal stiffness, eq 46).
    tip, tip_slope : ndarray (N,)
        ``psi_j(L)`` and ``psi_j'(L)``.
    slope_mass : ndarray (N, N)
        ``int rho psi_i' psi_j' dx``.
    shortening_tip : ndarray (N, N)
        ``S_ij = int psi_i' psi_j' dx``: the foreshortening of the tip is
        ``-eta' S eta / 2`` (second order in the deflection).
    shortening_mass : ndarray (N, N)
        ``int rho (L - x) psi_i' psi_j' dx = int rho S_ij(x) dx`` with
        ``S_ij(x) = int_0^x psi_i' psi_j'``: the foreshortening's linear momentum.
    shortening_moment : ndarray (N, N)
        ``int rho (L^2 - x^2)/2 psi_i' psi_j' dx = int rho x S_ij(x) dx``; it is also the
        geometric stiffness of a link spinning about its joint at unit rate (axial force
        ``int_x^L rho xi dxi``).
    x, weights : ndarray (Q,)
        The Gauss-Legendre rule used (m), for further integrals of the same accuracy.
    """

    modes: LinkModes
    mass: float
    first_moment: float
    inertia: float
    root: np.ndarray
    alpha: np.ndarray
    h: np.ndarray
    m: np.ndarray
    k: np.ndarray
    tip: np.ndarray
    tip_slope: np.ndarray
    slope_mass: np.ndarray
    shortening_tip: np.ndarray
    shortening_mass: np.ndarray
    shortening_moment: np.ndarray
    x: np.ndarray
    weights: np.ndarray


def modal_integrals(modes: LinkModes, n_points: int | None = None) -> ModalIntegrals:
    """Modal integrals of ``modes`` by Gauss-Legendre quadrature.

    Parameters
    ----------
    modes : LinkModes
    n_points : int, optional
        Gauss points; default :func:`quadrature_points` of the highest mode, which is
        exact to round-off.

    Returns
    -------
    ModalIntegrals
    """
    if not isinstance(modes, LinkModes):
        raise ValueError(f"modes must be a LinkModes, got {type(modes).__name__}")
    if n_points is None:
        n_points = quadrature_points(modes.lam[-1])
    elif isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)) or n_points < 2:
        raise ValueError(f"n_points must be an integer >= 2, got {n_points!r}")
    lk = modes.link
    L, rho = lk.length, lk.rho
    x, w = gauss_legendre(L, n_points)
    psi = joint_shapes(modes, x, 0)
    d1 = joint_shapes(modes, x, 1)
    d2 = joint_shapes(modes, x, 2)
    ends = np.array([L])

    def gram(a, b, weight):
        return (a * (w * weight)[:, None]).T @ b

    one = np.ones_like(x)
    return ModalIntegrals(
        modes=modes, mass=rho * L, first_moment=rho * L ** 2 / 2.0, inertia=rho * L ** 3 / 3.0,
        root=modes.eval(np.zeros(1), 0)[0],
        alpha=rho * (w @ psi), h=rho * ((w * x) @ psi),
        m=gram(psi, psi, rho * one), k=gram(d2, d2, lk.EI * one),
        tip=joint_shapes(modes, ends, 0)[0], tip_slope=joint_shapes(modes, ends, 1)[0],
        slope_mass=gram(d1, d1, rho * one), shortening_tip=gram(d1, d1, one),
        shortening_mass=gram(d1, d1, rho * (L - x)),
        shortening_moment=gram(d1, d1, rho * (L ** 2 - x ** 2) / 2.0),
        x=x, weights=w)


# -- the bases of a chain's links ------------------------------------------------------------
def parse_basis(basis, n_links: int) -> tuple[str, ...]:
    """One family per link from a basis spec.

    Parameters
    ----------
    basis : str or sequence of str
        One family name for every link, or a comma-separated list (or a sequence) with one
        entry per link; see :data:`sim.modes.FAMILIES`.
    n_links : int

    Returns
    -------
    tuple of str
    """
    if isinstance(basis, str):
        names = [b.strip() for b in basis.split(",")]
    else:
        try:
            names = [str(b).strip() for b in basis]
        except TypeError:
            raise ValueError(f"basis must be a family name or a comma-separated list of "
                             f"families, got {basis!r}") from None
    for b in names:
        if b not in BASIS_NAMES:
            raise ValueError(f"basis: unknown family {b!r}; the families are "
                             f"{', '.join(BASIS_NAMES)}")
    if len(names) == 1:
        names = names * n_links
    if len(names) != n_links:
        raise ValueError(f"basis: give one family, or one per link ({n_links}), got {len(names)}")
    return tuple(names)


def _modes_per_link(n_modes, n_links: int) -> tuple[int, ...]:
    counts = [n_modes] if np.isscalar(n_modes) else list(n_modes)
    if len(counts) == 1:
        counts = counts * n_links
    if len(counts) != n_links:
        raise ValueError(f"n_modes: give one count, or one per link ({n_links}), got {len(counts)}")
    for c in counts:
        if isinstance(c, bool) or not isinstance(c, (int, np.integer)) or c < 1:
            raise ValueError(f"n_modes must be an integer >= 1 per link, got {n_modes!r}")
    return tuple(int(c) for c in counts)


def link_bases(chain: Chain, basis="mass-augmented", n_modes=5) -> tuple[LinkModes, ...]:
    """The assumed modes of every link of ``chain``.

    A ``mass-augmented`` entry for link i carries the mass outboard of it,
    ``chain.outboard_mass(i)`` (the payload included), the paper's guideline; where that is
    zero (the last link without payload) the link gets plain pinned-free modes.  ``hub`` gives
    link 1 the base (its hub spring and inertia, or the clamp) in its root condition and the
    outboard mass at its tip (:func:`hub_modes`); on an inner link it means mass-augmented.
    At a clamped base link 1 needs zero root slope: a family other than clamped-free or hub
    becomes hub (for mass-augmented) or clamped-free (the others).  At a pinned outboard end
    the last link takes :func:`pinned_tip_modes` whatever its entry.

    Parameters
    ----------
    chain : Chain
    basis : str or sequence of str
        See :func:`parse_basis`.
    n_modes : int or sequence of int
        Modes per link (one count for all, or one per link).
    """
    families = list(parse_basis(basis, chain.n))
    counts = _modes_per_link(n_modes, chain.n)
    clamped = chain.inboard == "clamped" or chain.hub.locked
    if clamped and families[0] not in ("clamped-free", HUB):
        # a clamped root needs zero root slope, so that link 1's frame is the root tangent
        # and theta_1 = 0 exactly: the hub family at k = inf, with the outboard mass
        # (mass-augmented) or without it (pinned-free, free-free)
        families[0] = HUB if families[0] == "mass-augmented" else "clamped-free"
    out = []
    for i, (fam, lk, N) in enumerate(zip(families, chain.links, counts)):
        if fam == HUB and i == 0:
            # a finite hub spring stays on theta_1 (:mod:`sim.amm.linear`): in the root
            # condition it would make the family complete without theta_1's shape x
            if chain.n == 1 and chain.outboard == "pinned":
                out.append(pinned_tip_modes(lk, N, "clamped" if clamped else "pinned"))
                continue
            out.append(hub_modes(lk, N, math.inf if clamped else 0.0, chain.hub.J,
                                 tip_mass=chain.outboard_mass(0)))
            continue
        if fam == HUB:  # an inner link's root is a joint, not the base
            fam = "mass-augmented"
        if i == chain.n - 1 and chain.outboard == "pinned":
            out.append(pinned_tip_modes(lk, N, "clamped" if clamped and i == 0 else "pinned"))
            continue
        m = chain.outboard_mass(i) if fam == "mass-augmented" else 0.0
        out.append(link_modes("pinned-free" if fam == "mass-augmented" and m == 0.0 else fam,
                              lk, N, tip_mass=m))
    return tuple(out)


def chain_integrals(chain: Chain, basis="mass-augmented", n_modes=5) -> tuple[ModalIntegrals, ...]:
    """:func:`sim.modes.modal_integrals` of every link's basis (:func:`link_bases`)."""
    return tuple(modal_integrals(m) for m in link_bases(chain, basis, n_modes))


def coordinate_offsets(integrals) -> np.ndarray:
    """Index of each link's joint angle in q; ``offsets[-1]`` is the size of q."""
    sizes = [1 + I.modes.n_modes for I in integrals]
    return np.concatenate([[0], np.cumsum(sizes)]).astype(int)
