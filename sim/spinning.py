"""What every model linearized about a steady spin shares: the straight relative equilibrium,
the base condition and the gyroscopic eigen-solution.

A chain spinning steadily at W about its base has the straight radial chain as its relative
equilibrium (moment-free inner joints).  Linearized in the co-rotating frame a model is
``M x'' + G x' + K x = 0`` with G skew (Coriolis) and K holding the centrifugal softening and
tension; :func:`gyroscopic_frequencies` solves it.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.linalg import eig, eigh, lu_factor, lu_solve

from flexchain.sim.options import option
from flexchain.truth.chain import Chain
from flexchain.truth.checks import OptionError

BASES = ("pinned", "clamped")

#: The option of every model that linearizes about a steady spin (``--spin-rate``).
SPIN_RATE = option(0.0, help="linearize about the steady spin at this rate about the base "
                   "(the straight radial chain, co-rotating frame, gyroscopic terms kept); "
                   "time runs need 0", unit="rad/s", lo=0.0, hi=1e6, metavar="W")


def refuse_spin_in_run(options) -> None:
    """Time runs start from rest or a rigid coast, not from a steady spin."""
    if options.spin_rate:
        raise OptionError("spin_rate", "must be 0 to simulate: it sets the steady spin that "
                          "linearize is about; a run starts from --rates instead")


def straight(chain: Chain, joints: bool = False) -> Chain:
    """The pinned-free chain the models build for a spinning ``chain``: every reference angle
    0 (the relative equilibrium), the base as a plain pin (a clamped base is imposed by the
    linearization, not by the chain).

    Parameters
    ----------
    chain : Chain
    joints : bool
        Keep the joint springs, inertias and masses and a hub spring or inertia (a model that
        carries them, such as amm).  An elastic joint at a reference angle != 0 is then
        refused, as the spinning truth refuses it (its spring would be loaded, the
        equilibrium not straight), and so is a locked inner joint; a locked hub is the
        clamped base and is dropped.  Without ``joints`` all joint data is refused, and a
        hub other than a free or locked one.
    """
    hub = chain.hub
    if joints:
        for j, (jt, th) in enumerate(zip(chain.joints, chain.theta)):
            if jt.locked:
                raise OptionError("joint", f"joint {j + 1} is locked (k = inf): the models "
                                           f"linearized about a spin take finite springs")
            if jt.k > 0.0 and th != 0.0:
                raise OptionError("joint", f"joint {j + 1} is elastic (k = {jt.k:g}) at "
                                           f"theta_{j + 2} = {th:g} rad != 0; spinning, its "
                                           f"spring would be loaded and the equilibrium not "
                                           f"straight (use theta = 0)")
        return replace(chain, inboard="pinned", theta=(0.0,) * (chain.n - 1),
                       hub=None if hub.locked else hub)
    if not all(j.is_default for j in chain.joints):
        raise OptionError("joint", "this model linearized about a spin takes moment-free inner "
                                   "pins only (k = J = m = 0); the spinning truth takes joints")
    if not hub.is_default and not (hub.locked and hub.J == 0.0):
        raise OptionError("hub", "this model linearized about a spin takes a free or locked "
                                 "(k=inf, J=0) base only")
    return replace(chain, inboard="pinned", theta=(0.0,) * (chain.n - 1), joints=None, hub=None)


def base_of(chain: Chain, base: str | None) -> str:
    """The base condition: ``base`` if given, else the chain's inboard end (duck-typed: a
    ``"clamped"`` inboard end or a hub with ``k = inf`` is clamped); a pinned chain may be
    clamped by ``base="clamped"``, as in :func:`flexchain.truth.spin.spinning_frequencies`."""
    clamped = chain.inboard == "clamped" or chain.hub.locked
    if base is None:
        base = "clamped" if clamped else chain.inboard
    if base not in BASES:
        raise OptionError("ends", f"the base of a spinning chain must be one of {BASES}, "
                                  f"got {base!r}")
    if clamped and base != "clamped":
        raise OptionError("ends", f"base={base!r} contradicts the chain's clamped base")
    if chain.outboard != "free":
        raise OptionError("ends", f"the outboard end of a spinning chain must be free, got "
                                  f"{chain.outboard!r}")
    return base


def check_spin_rate(spin_rate) -> float:
    W = float(spin_rate)
    if not np.isfinite(W) or W < 0:
        raise OptionError("spin_rate", f"must be finite and >= 0 (rad/s), got {spin_rate!r}")
    return W


#: Zero modes: ``|lambda|^2 <= ZERO_RTOL * max|omega^2|``.  The ANCF chain's rigid rotation
#: under spin was measured at <= 1e-18 of its largest omega^2 (2 links, 16 elements, EA = 1e9
#: EI/L^2), a 2-link lag mode at W = 0.25 rad/s at 2e-14 of it; the amm's zero modes are exact.
ZERO_RTOL = 1e-16


def gyroscopic_frequencies(M, G, K, rtol: float = 1e-7, zero_rtol: float = ZERO_RTOL):
    """Frequencies of ``M x'' + G x' + K x = 0``, by shift-invert of its first-order form.

    The first-order matrix ``A = [[0, I], [-M^-1 K, -M^-1 G]]`` of a stiff model (ANCF's axial
    modes) has a norm ~omega_max^2, so a plain eigen-solution would leave the low
    frequencies with an absolute error ~eps omega_max^2.  The eigenvalues mu of
    ``(A - sigma I)^-1`` (sigma real, a quarter of the lowest undamped frequency) give
    ``lambda = sigma + 1/mu`` with a relative error ~eps lambda/|sigma| on the low ones.

    Returns
    -------
    frequencies : ndarray
        ``Im(lambda)`` of the oscillating eigenvalues (Im > 0, Re <= rtol |lambda|: stable or
        damped), ascending.
    zero_modes : int
        Eigenvalue pairs with ``|lambda|^2 <= zero_rtol * max|omega^2|`` (the undamped
        estimate's largest), each zero mode being a double zero.
    unstable : int
        Eigenvalues with ``Re(lambda) > rtol |lambda|`` beyond the zero ones.
    """
    n = M.shape[0]
    w2 = eigh(0.5 * (K + K.T), 0.5 * (M + M.T), eigvals_only=True)   # undamped estimate
    floor = zero_rtol * np.max(np.abs(w2))
    pos = w2[w2 > floor]
    sigma = -0.25 * float(np.sqrt(pos.min())) if pos.size else -1.0
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ G]])
    lu = lu_factor(A - sigma * np.eye(2 * n))
    mu = eig(lu_solve(lu, np.eye(2 * n)), right=False)
    with np.errstate(divide="ignore"):
        lam = sigma + 1.0 / mu
    lam = lam[np.isfinite(lam)]
    zero = np.abs(lam) ** 2 <= floor
    unstable = int(np.sum((lam.real > rtol * np.abs(lam)) & ~zero))
    # oscillating: stable (Re ~ 0) or damped; a damped mode is kept, not dropped
    osc = lam[~zero & (lam.imag > rtol * np.abs(lam)) & (lam.real <= rtol * np.abs(lam))]
    return np.sort(osc.imag), int(round(np.sum(zero) / 2)), unstable
