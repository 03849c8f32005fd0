"""The one description of a planar chain of Euler-Bernoulli links that every model reads.

A chain is links 1..n joined by moment-free pins.  Link ``i`` runs from joint ``i-1``
(inboard) to joint ``i`` (outboard); joint 0 is the inboard end of the chain and joint
``n`` its outboard end.  Each end is ``"pinned"`` (a moment-free pin to ground) or
``"free"``.  The reference relative angle ``theta[i-2]`` (theta_i in the paper) is the
angle from the undeformed axis of link ``i-1`` to that of link ``i``, counter-clockwise
positive, in radians.  The absolute orientation of link 1 does not change the spectrum;
models that need it (gravity, time histories) take it as an initial condition.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Iterable, Sequence

import numpy as np

END_CONDITIONS = ("pinned", "free")
#: The end-condition pairs by name, as the CLI's ``--ends`` spells them.
ENDS = {
    "pinned-free": ("pinned", "free"),
    "free-free": ("free", "free"),
    "pinned-pinned": ("pinned", "pinned"),
    "free-pinned": ("free", "pinned"),
}


def _positive(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def _finite(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return v


def parse_ends(ends: str) -> tuple[str, str]:
    """Split an end-condition name such as ``"pinned-free"`` into (inboard, outboard)."""
    if ends not in ENDS:
        raise ValueError(f"ends must be one of {', '.join(ENDS)}; got {ends!r}")
    return ENDS[ends]


@dataclass(frozen=True)
class Link:
    """One uniform Euler-Bernoulli link.

    Parameters
    ----------
    length : float
        Axial length L > 0 (m).
    rho : float
        Mass per unit length > 0 (kg/m).
    EI : float
        Bending stiffness > 0 (N m^2).
    """

    length: float = 1.0
    rho: float = 1.0
    EI: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "length", _positive("link length L", self.length))
        object.__setattr__(self, "rho", _positive("link mass per length rho", self.rho))
        object.__setattr__(self, "EI", _positive("link bending stiffness EI", self.EI))

    @property
    def mass(self) -> float:
        return self.rho * self.length

    def beta(self, omega):
        """Wavenumber beta = (rho omega^2 / EI)^(1/4) for a circular frequency omega."""
        return (self.rho / self.EI) ** 0.25 * np.sqrt(np.abs(omega))

    def to_dict(self) -> dict:
        return {"L": self.length, "rho": self.rho, "EI": self.EI}


@dataclass(frozen=True)
class Chain:
    """A planar chain of links joined by moment-free pins, at reference relative angles.

    Parameters
    ----------
    links : sequence of Link
        Links 1..n, inboard first (n >= 1).
    inboard, outboard : {"pinned", "free"}
        End conditions of joint 0 and joint n.
    theta : sequence of float
        Reference relative angles theta_2..theta_n in radians (n - 1 values).
    tip_mass : float
        A point mass (payload) at the outboard end, >= 0.  Zero by default; the paper's
        chains have none.

    Raises
    ------
    ValueError
        Naming the parameter and its allowed range, for any bad value.
    """

    links: tuple[Link, ...]
    inboard: str = "pinned"
    outboard: str = "free"
    theta: tuple[float, ...] = ()
    tip_mass: float = 0.0

    def __post_init__(self):
        links = tuple(self.links) if isinstance(self.links, Iterable) else None
        if not links:
            raise ValueError("links must be a non-empty sequence of Link (n >= 1)")
        for i, lk in enumerate(links, start=1):
            if not isinstance(lk, Link):
                raise ValueError(f"links[{i - 1}] must be a Link, got {type(lk).__name__}")
        object.__setattr__(self, "links", links)
        for name in ("inboard", "outboard"):
            v = getattr(self, name)
            if v not in END_CONDITIONS:
                raise ValueError(f"{name} end condition must be one of {END_CONDITIONS}, got {v!r}")
        theta = self.theta
        if isinstance(theta, (int, float)):
            theta = (theta,)
        theta = tuple(_finite(f"theta_{i + 2} (rad)", t) for i, t in enumerate(theta))
        if len(theta) != len(links) - 1:
            raise ValueError(
                f"theta must hold n - 1 = {len(links) - 1} reference angles (theta_2..theta_n) "
                f"for {len(links)} links, got {len(theta)}")
        object.__setattr__(self, "theta", theta)
        tm = _finite("tip_mass", self.tip_mass)
        if tm < 0.0:
            raise ValueError(f"tip_mass must be a finite number >= 0, got {self.tip_mass!r}")
        object.__setattr__(self, "tip_mass", tm)

    # -- construction helpers -------------------------------------------------------------
    @classmethod
    def uniform(cls, n: int = 2, ends: str = "pinned-free", theta: Sequence[float] | float = (),
                length: float = 1.0, rho: float = 1.0, EI: float = 1.0,
                tip_mass: float = 0.0) -> "Chain":
        """n identical links; ``ends`` by name (e.g. ``"pinned-free"``)."""
        if not isinstance(n, int) or isinstance(n, bool) or n < 1:
            raise ValueError(f"n (number of links) must be an integer >= 1, got {n!r}")
        inboard, outboard = parse_ends(ends)
        if isinstance(theta, (int, float)):
            theta = (theta,)
        return cls(links=tuple(Link(length, rho, EI) for _ in range(n)), inboard=inboard,
                   outboard=outboard, theta=tuple(theta), tip_mass=tip_mass)

    @classmethod
    def from_dict(cls, d: dict) -> "Chain":
        """Inverse of :meth:`to_dict`."""
        links = tuple(Link(x["L"], x["rho"], x["EI"]) for x in d["links"])
        return cls(links=links, inboard=d["inboard"], outboard=d["outboard"],
                   theta=tuple(d.get("theta_rad", ())), tip_mass=d.get("tip_mass", 0.0))

    def with_theta(self, theta: Sequence[float] | float) -> "Chain":
        """The same chain at other reference angles (radians)."""
        if isinstance(theta, (int, float)):
            theta = (theta,)
        return replace(self, theta=tuple(theta))

    # -- derived quantities ---------------------------------------------------------------
    @property
    def n(self) -> int:
        return len(self.links)

    @property
    def ends(self) -> str:
        return f"{self.inboard}-{self.outboard}"

    @property
    def absolute_angles(self) -> tuple[float, ...]:
        """Orientation of each link's undeformed axis, link 1 along the x axis."""
        out, a = [0.0], 0.0
        for t in self.theta:
            a += t
            out.append(a)
        return tuple(out)

    @property
    def total_mass(self) -> float:
        return sum(lk.mass for lk in self.links) + self.tip_mass

    @property
    def total_length(self) -> float:
        return sum(lk.length for lk in self.links)

    def outboard_mass(self, i: int) -> float:
        """Mass outboard of link ``i`` (0-based): links i+1..n and the tip mass."""
        return sum(lk.mass for lk in self.links[i + 1:]) + self.tip_mass

    def to_dict(self) -> dict:
        """A JSON-ready description (angles in radians and degrees)."""
        return {
            "n": self.n,
            "ends": self.ends,
            "inboard": self.inboard,
            "outboard": self.outboard,
            "links": [lk.to_dict() for lk in self.links],
            "theta_rad": list(self.theta),
            "theta_deg": [math.degrees(t) for t in self.theta],
            "tip_mass": self.tip_mass,
        }
