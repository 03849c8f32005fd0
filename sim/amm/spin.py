"""The native assumed-modes model linearized about a steady spin (issue 13, item 4).

The relative equilibrium is the straight radial chain turning at the rate W about its base
(``q = 0``, ``q' = W e_theta1``): the centrifugal field is axial there, so no coordinate other
than theta_1 moves, with or without the foreshortening.  The equations of motion of
:class:`~flexchain.sim.amm.model.AMMModel` do not depend on theta_1 (the chain is rotation
invariant without gravity), so their linearization about this motion is the co-rotating one:

    M0 dq'' + G dq' + K dq = 0,     G = -df/dq',  K = -df/dq   at (q0, q0'),

with ``d theta_1`` the rotation relative to the turning frame.  ``G`` holds the gyroscopic
(Coriolis) coupling, K the elastic stiffness, the centrifugal softening and (with
``stiffening``) the centrifugal tension of the foreshortening.  f is quadratic in q', so the
central differences in q' are exact up to round-off; in q they are central differences with a
relative error ~1e-10.  The quadratic eigenproblem is solved in first-order form; a stable
gyroscopic system has eigenvalues ``+-i omega``.

Base: ``"pinned"`` keeps theta_1 (a free pin on the axis: its rotation is a zero mode at any
W); ``"clamped"`` prescribes theta_1 = W t, which drops d theta_1, and needs link 1 in the
clamped-free family (whose frame is the root tangent).

Without ``stiffening`` the model has no centrifugal tension.  At a clamped base it then tends,
as the modes grow, to the tension-free truth ``omega^2 = Omega_0^2 - W^2``
(:func:`flexchain.truth.spin.tension_free_frequencies`); a pinned base keeps the exact rigid
kinematics of the joint angles, so its tension-free limit depends on the basis (measured in
``docs/notes/spinmodels.md``).
"""
from __future__ import annotations

import time

import numpy as np

from flexchain.sim.modal import ModalResult
from flexchain.truth.chain import Chain
from flexchain.truth.checks import OptionError
from flexchain.sim.spinning import base_of, check_spin_rate, gyroscopic_frequencies, straight

#: Relative step of the central differences in q (per coordinate, times its scale).
FD_STEP = 1e-5


def spin_matrices(model, spin_rate: float, step: float = FD_STEP):
    """``(M0, G, K, residual)`` of ``model`` linearized about its steady spin at ``spin_rate``.

    Parameters
    ----------
    model : AMMModel
        Of the straight chain (:func:`straight`), no gravity.
    spin_rate : float
        W (rad/s).
    step : float
        Relative step of the central differences in q.

    Returns
    -------
    M0, G, K : ndarray (nq, nq)
        Mass, gyroscopic (``-df/dq'``) and stiffness (``-df/dq``) matrices.
    residual : float
        ``|M0^-1 f(q0, q0')|`` (1/s^2): zero when the straight spin is a relative equilibrium.
    """
    nq = model.nq
    q0 = np.zeros(nq)
    qd0 = np.zeros(nq)
    qd0[model.theta_index[0]] = spin_rate
    M0, f0 = model.mass_force(q0, qd0)
    K = np.empty((nq, nq))
    G = np.empty((nq, nq))
    # a unit eta deflects by ~1/sqrt(mass); the angles are radians
    scale = np.full(nq, 1.0)
    for i, e in enumerate(model.eta_index):
        scale[e] = 1.0 / np.sqrt(model.chain.links[i].rho * model.chain.links[i].length)
    for j in range(nq):
        h = step * scale[j]
        dq = np.zeros(nq)
        dq[j] = h
        fp = model.mass_force(q0 + dq, qd0)[1]
        fm = model.mass_force(q0 - dq, qd0)[1]
        K[:, j] = -(fp - fm) / (2 * h)
        fp = model.mass_force(q0, qd0 + dq / scale[j])[1]
        fm = model.mass_force(q0, qd0 - dq / scale[j])[1]
        G[:, j] = -(fp - fm) / (2 * h / scale[j])
    # a q'' = 0 motion needs M0^-1 f0 = 0; M0 q0'' also enters df/dq only through q0'' = 0
    residual = float(np.linalg.norm(np.linalg.solve(M0, f0)))
    return M0, G, K, residual


def linearize_spin(chain: Chain, spin_rate: float, basis="clamped-free", n_modes=5, *,
                   stiffening: bool = True, base: str | None = None,
                   count: int | None = None) -> ModalResult:
    """In-plane frequencies of the assumed-modes chain spinning steadily at ``spin_rate``.

    Parameters
    ----------
    chain : Chain
        Pinned-free (the amm's chain); its reference angles are not used (the relative
        equilibrium is straight).  Joint springs (at theta = 0), joint masses, hub inertias
        and a hub spring (to the turning frame) are the model's (:func:`straight` with
        ``joints=True``).
    spin_rate : float
        W >= 0 (rad/s) about the base.
    basis, n_modes
        As :class:`~flexchain.sim.amm.model.AMMModel`.
    stiffening : bool
        The foreshortening (centrifugal tension); without it the model misses the tension.
    base : {"pinned", "clamped"}, optional
        Default the chain's inboard end (:func:`base_of`).
    count : int, optional
        Keep the lowest ``count`` frequencies.

    Returns
    -------
    ModalResult
        ``settings`` with ``spin_rate``, ``base``, ``stiffening``, ``equilibrium_residual``,
        ``unstable_modes`` and ``status`` (``"ok"``, or why the frequencies are not a stable
        spectrum).
    """
    from flexchain.sim.amm.model import AMMModel

    W = check_spin_rate(spin_rate)
    base = base_of(chain, base)
    t0 = time.perf_counter()
    sc = straight(chain, joints=True)
    # the model's own bases (sim.amm.joints.chain_bases: enriched next to springs and hubs)
    model = AMMModel(sc, basis, n_modes, stiffening=stiffening)
    if base == "clamped" and model.link_modes[0].family != "clamped-free":
        raise OptionError("basis", f"link 1 must be clamped-free for a clamped base (its "
                                   f"frame is then the root tangent), got "
                                   f"{model.link_modes[0].family!r}")
    M, G, K, residual = spin_matrices(model, W)
    if base == "clamped":
        keep = np.delete(np.arange(model.nq), model.theta_index[0])
        M, G, K = (X[np.ix_(keep, keep)] for X in (M, G, K))
    t1 = time.perf_counter()
    freqs, zero, unstable = gyroscopic_frequencies(M, G, K)
    # zero modes: a free base pin's rotation; at rest also every inner pin without a spring
    free_base = base == "pinned" and sc.hub.k == 0.0
    expected = int(free_base) + (sum(j.k == 0.0 for j in sc.joints) if W == 0.0 else 0)
    status = "ok"
    if unstable:
        status = (f"unstable: {unstable} eigenvalue(s) with a positive real part; the steady "
                  f"spin is not stable in this model (without stiffening the centrifugal "
                  f"softening exceeds the bending stiffness)")
    if count is not None:
        freqs = freqs[:count]
    settings = {"basis": [m.family for m in model.link_modes],
                "modes": [m.n_modes for m in model.link_modes], "stiffening": bool(stiffening),
                "spin_rate": W, "base": base, "coordinates": int(M.shape[0]),
                "equilibrium_residual": residual, "unstable_modes": unstable, "status": status}
    return ModalResult(chain=chain, model="amm", settings=settings, frequencies=freqs,
                       zero_modes=zero, expected_zero_modes=expected,
                       mass_condition=float(np.linalg.cond(M)),
                       wall_s={"build": t1 - t0, "solve": time.perf_counter() - t1})
