"""Assumed-mode bases for joints that carry moments: each family enriched by two static shapes.

A joint spring or hub inertia puts a bending moment on the link ends it touches; every
family of :mod:`flexchain.sim.modes` has ``w''(L) = 0`` at its free tip (and pinned-free also
``w''(0) = 0``), a natural boundary condition the exact motion then violates, and the
frequencies converge only like 1/N (measured: 1.1 % at 16 modes for k = 3 EI/L between two
unit links).  Appending ``x^2 / L`` and ``x^3 / L^2`` (``w = w' = 0`` at the joint, so they
are admissible in every family's frame) makes the end moments ``w''(0)`` and ``w''(L)`` free,
and the convergence algebraic of high order again (``docs/notes/servo.md``).  They are
appended orthonormalized against the rigid rotation and the family (:func:`enriched`), which
keeps the chain's mass matrix well conditioned.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexchain.sim.modes import LinkModes, gauss_legendre, link_bases, quadrature_points
from flexchain.truth.chain import Chain

#: Powers of the static shapes appended to an enriched link's modes.
POWERS = (2, 3)
#: Families whose modes have w'(0) = 0 (the link's frame is its root tangent).
ROOT_TANGENT_FAMILIES = ("clamped-free", "hub")


@dataclass(frozen=True)
class EnrichedModes(LinkModes):
    """A family's N modes followed by the static shapes ``L (x/L)^p``, p in ``powers``,
    orthonormalized against the family.

    Each appended column is ``[x, phi_1..phi_N, L (x/L)^p...] @ mix[:, q]``: what the static
    shape adds to the span of the rigid rotation and the family, orthonormal to both (and to
    the other appended column) in the family's mass product (:func:`enriched`).

    ``omega`` holds the family's frequencies and then each appended shape's Rayleigh quotient
    (the modal damping reads it); ``lam`` stays the family's.

    Attributes
    ----------
    mix : ndarray (1 + N + P, P)
        Coefficients of the appended shapes on the rigid rotation ``x``, the family's modes
        and the raw static shapes (P = len(powers)).
    powers : tuple of int
        :data:`POWERS`, or ``(2,)`` on a link with a clamped root (:func:`enriched`).
    """

    mix: np.ndarray = None
    powers: tuple = POWERS

    @property
    def n_modes(self) -> int:
        return int(self.lam.size) + len(self.powers)

    def raw(self, x, derivative: int = 0) -> np.ndarray:
        """``[x, phi_1..phi_N, L (x/L)^p...]`` (or a derivative) at ``x``: (len(x), 1 + N + P)."""
        base = super().eval(x, derivative)
        L = self.link.length
        s = np.clip(np.atleast_1d(np.asarray(x, dtype=float)) / L, 0.0, 1.0)
        rigid = (s * L if derivative == 0 else np.full_like(s, 1.0 if derivative == 1 else 0.0))
        cols = [math.perm(p, derivative) * s ** (p - derivative) * L ** (1 - derivative)
                if derivative <= p else np.zeros_like(s) for p in self.powers]
        return np.column_stack([rigid, base, *cols])

    def eval(self, x, derivative: int = 0) -> np.ndarray:
        raw = self.raw(x, derivative)
        return np.column_stack([raw[:, 1:1 + self.lam.size], raw @ self.mix])


def enriched(modes: LinkModes) -> EnrichedModes:
    """``modes`` with the static shapes appended.

    The raw shapes ``x^2/L, x^3/L^2`` lie close to the span of the rigid rotation and a few
    smooth modes: appended as they are, the chain's mass matrix is nearly singular and
    implicit integrators see huge, nearly cancelling coordinate rates whose centrifugal terms
    stall Newton (docs/notes/amjoints.md).  So each appended shape is what it adds to the
    span, orthonormal to the rigid rotation, the modes and the other appended shape in the
    family's own product ``int rho f g + tip_mass f(L) g(L)`` (a Householder QR at Gauss
    points): the same span, so the same frequencies, in well-conditioned coordinates.

    A clamped root (w'(0) = 0 in every mode) takes x^2 only: ``3 x^2 - x^3`` has w''(L) = 0
    and is then within 2e-5 of four modes' span (the Gram matrix's smallest eigenvalue 3e-10;
    1e-12 with the tip mass), which no orthonormalization makes a useful direction
    (docs/notes/clamped.md).
    """
    powers = (2,) if modes.family == "clamped-free" or (
        modes.family == "hub" and math.isinf(modes.root_stiffness)) else POWERS
    P, N = len(powers), modes.n_modes
    link = modes.link
    x, w = gauss_legendre(link.length, quadrature_points(modes.lam[-1]) + 8)
    fields = dict(family=modes.family, link=link, tip_mass=modes.tip_mass, lam=modes.lam,
                  coef=modes.coef, root_stiffness=modes.root_stiffness,
                  root_inertia=modes.root_inertia, powers=powers)
    probe = EnrichedModes(omega=modes.omega, mix=np.zeros((1 + N + P, P)), **fields)
    # joint-relative, as the chain sees them (sim.modes.joint_shapes: free-free modes move
    # their root)
    root = probe.raw(np.zeros(1))
    rows = (probe.raw(x) - root) * np.sqrt(link.rho * w)[:, None]
    tip = (probe.raw(np.array([link.length])) - root) * math.sqrt(modes.tip_mass)
    # a family whose frame is the root tangent (w'(0) = 0: clamped-free, hub) keeps it: its
    # appended shapes take no part of the rigid rotation x, whose root slope is 1
    first = 1 if modes.family in ROOT_TANGENT_FAMILIES else 0
    R = np.linalg.qr(np.vstack([rows, tip])[:, first:], mode="r")
    mix = np.zeros((1 + N + P, P))
    mix[first:] = np.linalg.solve(R, np.eye(R.shape[0]))[:, -P:] * np.sign(np.diag(R)[-P:])
    d2 = probe.raw(x, 2) @ mix
    stiff = np.sqrt(np.einsum("gq,g->q", d2 ** 2, link.EI * w))  # unit mass: sqrt(Rayleigh)
    return EnrichedModes(omega=np.concatenate([modes.omega, stiff]), mix=mix, **fields)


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
