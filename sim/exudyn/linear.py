"""Natural frequencies of the Exudyn models (ANCF cables, floating frame) of a chain.

``mbs.ComputeODE2Eigenvalues`` linearizes the assembled system about its initial state (the
undeformed chain at rest): mass matrix and the ODE2 Jacobian (analytic in both models), and,
with ``ignoreAlgebraicEquations=False``, projects both onto the null space of the constraint
Jacobian (dense SVD), which removes the pins.  It returns omega^2 of the constrained system,
signed here (``useAbsoluteValues=False``) so that an indefinite model shows.

Rigid modes are told apart by :func:`linearize.modal.split_rigid` with a tighter threshold
than its default: ``|omega^2| <= RIGID_RTOL * max|omega^2|``, ``RIGID_RTOL = 100 eps``.  The
default (``1e3 eps`` times the matrix size) is sized for a generic dense solve; here the
spectrum's top is the stiff axial modes of the ANCF cable (max omega^2 ~ 1e13 at
EA = 1e9 EI/L^2, 16 elements), so it would put the threshold above the first bending
frequency.  The Jacobians are analytic, and the rigid modes were measured at
``|omega^2| <= 6e-17 max|omega^2|`` in every chain tried (pinned/free ends, 2-3 links,
EA ratios 1e6..1e10), while the first bending omega^2 is ~5e-12 of the largest at 16
elements and EA = 1e9 EI/L^2: 100 eps leaves a factor of ~300 on the rigid side and ~250
on the elastic side there (the elastic margin shrinks like elements^-2 x ea_ratio^-1; the
floating-frame model, with no axial modes, has margins of 1e5 and more).
The count found is returned with the truth's count (``expected_zero_modes``) beside it.
"""
from __future__ import annotations

import time

import numpy as np

from flexchain.sim.modal import ModalResult, split_rigid
from flexchain.sim.exudyn import ancf as exudyn_ancf
from flexchain.sim.exudyn import ffrf as exudyn_ffrf
from flexchain.truth.chain import Chain
from flexchain.truth.stiffness import null_space_size

#: Relative rigid-mode threshold (of the largest |omega^2|); see the module docstring.
RIGID_RTOL = 100 * np.finfo(float).eps
#: The threshold for chains whose joints carry springs: a soft servo or hub spring puts an
#: elastic mode at omega^2 ~ 1e-14 of the top (0.32 rad/s under a hub spring k = 4 EI/L, 3
#: unit links, 16 elements), below RIGID_RTOL; the rigid modes stay at <= 6e-17 of it.
RIGID_RTOL_SPRINGS = 4 * np.finfo(float).eps

MODELS = ("ancf", "ffrf")


def omega_squared(system) -> np.ndarray:
    """Signed omega^2 of an assembled Exudyn system, constraints projected out, ascending."""
    import exudyn
    settings = exudyn.SimulationSettings()
    # at rest every joint spring is at its offset (no moment), so the connectors' Jacobian
    # derivative term is zero; Exudyn has none analytic for MarkerSuperElementRigid and
    # otherwise differentiates it numerically, which put the floating frame's rigid modes at
    # omega^2 ~ 1.5e-12 of the top instead of ~1e-17 (docs/exudyn.md)
    settings.staticSolver.newton.numericalDifferentiation.jacobianConnectorDerivative = False
    w2, _ = system.mbs.ComputeODE2Eigenvalues(simulationSettings=settings,
                                             useAbsoluteValues=False,
                                             ignoreAlgebraicEquations=False)
    return np.sort(np.asarray(w2, dtype=float))


def expected_zero_modes(chain: Chain) -> int:
    """The truth's count of zero-frequency modes (n pinned-free, n + 2 free-free...)."""
    if not chain.moment_free:
        from flexchain.truth.solve import natural_frequencies
        return int(natural_frequencies(chain, 1).zero_modes)
    return null_space_size(chain)


def _result(system, chain, model, settings, t_solve, count):
    w2 = omega_squared(system)
    wall_solve = time.perf_counter() - t_solve
    springs = chain.hub.k > 0 or any(j.k > 0 for j in chain.joints)
    rtol = RIGID_RTOL_SPRINGS if springs else RIGID_RTOL
    freqs, zero = split_rigid(w2, rtol=rtol)
    if count is not None:
        freqs = freqs[:count]
    settings = dict(settings)
    settings.update({"rigid_rtol": rtol, "coordinates": int(system.mbs.systemData.ODE2Size())})
    return ModalResult(chain=chain, model=model, settings=settings, frequencies=freqs,
                       zero_modes=zero, expected_zero_modes=expected_zero_modes(chain),
                       wall_s={"build": system.wall_build, "solve": wall_solve})


def linearize_ancf(chain: Chain, *, elements: int = exudyn_ancf.DEFAULT_ELEMENTS,
                   ea_ratio: float = exudyn_ancf.DEFAULT_EA_RATIO,
                   count: int | None = None) -> ModalResult:
    """Frequencies of the ANCF chain at rest.

    Parameters
    ----------
    chain : Chain
    elements : int
        ANCF elements per link.
    ea_ratio : float
        Axial stiffness as a multiple of EI / L^2 (default 1e9: see :mod:`sim.exudyn_ancf`).
    count : int, optional
        Keep only the lowest ``count`` elastic frequencies (all by default).

    Returns
    -------
    ModalResult
        ``model="ancf"``, settings ``elements``, ``ea_ratio``; ``wall_s`` build and solve.
    """
    model = exudyn_ancf.AncfModel(chain, elements=elements, ea_ratio=ea_ratio)
    system = exudyn_ancf.build(model)
    t0 = time.perf_counter()
    return _result(system, chain, "ancf", model.settings(), t0, count)


def linearize_ffrf(chain: Chain, *, modes: int = exudyn_ffrf.DEFAULT_MODES,
                   basis: str = exudyn_ffrf.DEFAULT_BASIS,
                   count: int | None = None) -> ModalResult:
    """Frequencies of the floating-frame chain at rest.

    Parameters
    ----------
    chain : Chain
    modes : int
        Elastic modes per link.
    basis : str
        Mode family (:data:`sim.exudyn_ffrf.BASES`), or one per link comma-separated.
    count : int, optional
        Keep only the lowest ``count`` elastic frequencies.

    Returns
    -------
    ModalResult
        ``model="ffrf"``, settings ``modes``, ``basis``.
    """
    model = exudyn_ffrf.FfrfModel(chain, modes=modes, basis=basis)
    system = exudyn_ffrf.build(model)
    t0 = time.perf_counter()
    return _result(system, chain, "ffrf", model.settings(), t0, count)


def linearize(chain: Chain, model: str = "ancf", **options) -> ModalResult:
    """Dispatch to :func:`linearize_ancf` or :func:`linearize_ffrf` by ``model``."""
    if model == "ancf":
        return linearize_ancf(chain, **options)
    if model == "ffrf":
        return linearize_ffrf(chain, **options)
    raise ValueError(f"model must be one of {MODELS}, got {model!r}")
