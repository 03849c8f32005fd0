"""Assumed-mode bases for joints that carry moments: each family enriched by two static shapes.

A joint spring or hub inertia puts a bending moment on the link ends it touches; every
family of :mod:`flexchain.sim.modes` has ``w''(L) = 0`` at its free tip (and pinned-free also
``w''(0) = 0``), a natural boundary condition the exact motion then violates, and the
frequencies converge only like 1/N (measured: 1.1 % at 16 modes for k = 3 EI/L between two
unit links).  Appending ``x^2 / L`` and ``x^3 / L^2`` (``w = w' = 0`` at the joint, so they
are admissible in every family's frame) makes the end moments ``w''(0)`` and ``w''(L)`` free,
and the convergence algebraic of high order again (``docs/notes/servo.md``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexchain.sim.modes import LinkModes, link_bases
from flexchain.truth.chain import Chain

#: Powers of the static shapes appended to an enriched link's modes.
POWERS = (2, 3)


@dataclass(frozen=True)
class EnrichedModes(LinkModes):
    """A family's N modes followed by the static shapes ``L (x/L)^p``, p in :data:`POWERS`.

    ``omega`` holds the family's frequencies and then each static shape's Rayleigh quotient
    (the modal damping and the step size read it); ``lam`` stays the family's.  ``powers``
    is :data:`POWERS`, or ``(2,)`` on a link with a clamped root (:func:`enriched`).
    """

    powers: tuple = POWERS

    @property
    def n_modes(self) -> int:
        return int(self.lam.size) + len(self.powers)

    def eval(self, x, derivative: int = 0) -> np.ndarray:
        base = super().eval(x, derivative)
        L = self.link.length
        s = np.clip(np.atleast_1d(np.asarray(x, dtype=float)) / L, 0.0, 1.0)
        cols = [math.perm(p, derivative) * s ** (p - derivative) * L ** (1 - derivative)
                if derivative <= p else np.zeros_like(s) for p in self.powers]
        return np.column_stack([base, *cols])


def _rayleigh(link, p: int) -> float:
    """sqrt(int EI w''^2 / int rho w^2) of ``w = L (x/L)^p``."""
    num = link.EI * (p * (p - 1)) ** 2 / (2 * p - 3) / link.length
    den = link.rho * link.length ** 3 / (2 * p + 1)
    return math.sqrt(num / den)


def enriched(modes: LinkModes) -> EnrichedModes:
    """``modes`` with the static shapes appended.  A clamped root (w'(0) = 0 in every mode)
    takes x^2 only: ``3 x^2 - x^3`` has w''(L) = 0 and is then within 2e-5 of four modes'
    span (the Gram matrix's smallest eigenvalue 3e-10; 1e-12 with the tip mass), which
    leaves the mass matrix singular to round-off and a run at tiny steps."""
    powers = (2,) if modes.family == "clamped-free" or (
        modes.family == "hub" and math.isinf(modes.root_stiffness)) else POWERS
    extra = [_rayleigh(modes.link, p) for p in powers]
    return EnrichedModes(family=modes.family, link=modes.link, tip_mass=modes.tip_mass,
                         lam=modes.lam, omega=np.concatenate([modes.omega, extra]),
                         coef=modes.coef, root_stiffness=modes.root_stiffness,
                         root_inertia=modes.root_inertia, powers=powers)


def moment_joints(chain: Chain) -> np.ndarray:
    """(n + 1,) bools: joint j (0 the base, n the tip) puts a moment on its links (k or J)."""
    out = np.zeros(chain.n + 1, dtype=bool)
    out[0] = chain.hub.k > 0.0 or chain.hub.J > 0.0
    out[1:chain.n] = [j.k > 0.0 or j.J > 0.0 for j in chain.joints]
    return out


def chain_bases(chain: Chain, basis="mass-augmented", n_modes=5) -> tuple[LinkModes, ...]:
    """:func:`flexchain.sim.modes.link_bases`, each link touching a joint with a spring or a
    hub inertia enriched (:func:`enriched`); moment-free chains get the plain families."""
    bases = link_bases(chain, basis, n_modes)
    mj = moment_joints(chain)
    # the hub family holds the base's moment in its root condition, a clamped root needs none
    # (the hub family's high modes, w''(0) = -J omega^2 w'(0), are clamped-like: with J > 0
    # x^2 is nearly in their span, and the enriched mass matrix turns singular)
    mj[0] &= not (bases[0].family == "hub" and chain.hub.J > 0.0 or chain.hub.locked)
    return tuple(enriched(m) if (mj[i] or mj[i + 1]) else m for i, m in enumerate(bases))
