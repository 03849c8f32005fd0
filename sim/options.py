"""Options of the models and of their runs, each stated once with its type, default, unit and
range, and checked in one place.

A model's options are a frozen dataclass deriving from :class:`Options` whose fields are made
with :func:`option`; constructing it checks every field (:class:`~flexchain.truth.checks.OptionError`
naming the field).  :class:`RunSpec` (how long and how to integrate) and :class:`InitialState`
(where a run starts) are the same kind of object.  The command line builds its flags from these
fields, so that a flag, its default and its check can never differ from the API's.
"""
from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields
from typing import Any, Callable

import numpy as np

from flexchain.truth.checks import OptionError, as_choice, as_float, as_int

__all__ = ["InitialState", "OptionError", "Options", "RunSpec", "option", "option_fields"]


def option(default, *, help: str, unit: str = "", kind: type = float, lo=None, hi=None,
           lo_open: bool = False, allow_inf: bool = False, choices=None,
           check: Callable[[str, Any], Any] | None = None, metavar: str | None = None,
           nargs: str | None = None, default_text: str | None = None):
    """A dataclass field that states its check and what the command line says of it.

    Parameters
    ----------
    default
        The one default (None: the model or the run decides, as ``help`` must say).
    help, unit : str
        What the option is, and its unit (shown by ``--help`` and in error messages).
    kind : {float, int, bool, str}
        The type a command-line value is converted to.
    lo, hi, lo_open, allow_inf
        Range of a number (``lo_open``: lo itself excluded).
    choices : sequence, optional
        The allowed values of a string option.
    check : callable, optional
        ``check(name, value) -> value`` for what the range cannot say (replaces the range check).
    metavar, nargs
        For the command line (``nargs="*"``: a list of numbers).
    default_text : str, optional
        What a None default means, for ``--help`` (e.g. "the model's").
    """
    meta = {"help": help, "unit": unit, "kind": kind, "lo": lo, "hi": hi, "lo_open": lo_open,
            "allow_inf": allow_inf, "choices": tuple(choices) if choices is not None else None,
            "check": check, "metavar": metavar, "nargs": nargs,
            "default_text": default_text}
    return field(default=default, metadata={"option": meta})


def option_fields(cls) -> dict:
    """``name -> (default, metadata)`` of the :func:`option` fields of an options class."""
    out = {}
    for f in fields(cls):
        if "option" in f.metadata:
            out[f.name] = (None if f.default is MISSING else f.default, f.metadata["option"])
    return out


def check_value(name: str, value, meta: dict):
    """One option's value checked against its metadata (None passes: 'the default decides')."""
    if value is None:
        return None
    if meta["check"] is not None:
        return meta["check"](name, value)
    kind = meta["kind"]
    if kind is bool:
        if not isinstance(value, (bool, np.bool_)):
            raise OptionError(name, f"must be true or false, got {value!r}")
        return bool(value)
    if kind is str:
        if meta["choices"] is not None:
            return as_choice(name, value, meta["choices"])
        if not isinstance(value, str):
            raise OptionError(name, f"must be a string, got {value!r}")
        return value
    lo = -math.inf if meta["lo"] is None else meta["lo"]
    hi = math.inf if meta["hi"] is None else meta["hi"]
    if meta["nargs"]:
        vals = np.atleast_1d(np.asarray(value, dtype=object)).ravel()
        return tuple(as_float(name, v, lo=lo, hi=hi, lo_open=meta["lo_open"], unit=meta["unit"])
                     for v in vals)
    if kind is int:
        return as_int(name, value, lo=int(lo) if lo != -math.inf else -(2 ** 62),
                      hi=None if hi == math.inf else int(hi))
    return as_float(name, value, lo=lo, hi=hi, lo_open=meta["lo_open"],
                    allow_inf=meta["allow_inf"], unit=meta["unit"])


@dataclass(frozen=True)
class Options:
    """Base of every options class: checks each :func:`option` field on construction."""

    def __post_init__(self):
        for name, (_, meta) in option_fields(type(self)).items():
            object.__setattr__(self, name, check_value(name, getattr(self, name), meta))

    def to_dict(self) -> dict:
        return {name: getattr(self, name) for name in option_fields(type(self))}


@dataclass(frozen=True)
class RunSpec(Options):
    """How a time-domain run integrates: length, method, step, tolerances, output, wall limit.

    ``None`` means the model's own choice, stated in its ``simulate``: the method (the first of
    ``Model.methods``), the fixed step and the output interval (dense enough that the record
    resolves every frequency the model can ring at).
    """

    duration: float = option(4.0, help="simulated time", unit="s", lo=0.0, hi=1e6, lo_open=True,
                             metavar="S")
    method: str | None = option(None, help="time integrator", kind=str, metavar="NAME",
                                default_text="the model's first method")
    step: float | None = option(None, help="fixed step of generalized-alpha, largest step of "
                                "DOP853", unit="s", lo=0.0, hi=1e3, lo_open=True, metavar="H",
                                default_text="the model's")
    rho_inf: float = option(1.0, help="generalized-alpha spectral radius in [0, 1] (1: no "
                            "numerical damping)", lo=0.0, hi=1.0, metavar="R")
    rtol: float = option(1e-10, help="DOP853 relative tolerance", lo=1e-14, hi=1e-2, metavar="R")
    atol: float = option(1e-12, help="DOP853 absolute tolerance", lo=1e-16, hi=1.0, metavar="A")
    stages: int | None = option(None, help="Gauss-Legendre stages (order 2 S)", kind=int, lo=1,
                                hi=3, metavar="S", default_text="the method's own, 3")
    newton: str | None = option(None, help="Newton of the compiled generalized-alpha loop: "
                                "reference (round-off parity with the Python loop) or modified "
                                "(faster; agrees to the Newton tolerance)", kind=str,
                                choices=("reference", "modified"), metavar="NAME",
                                default_text="reference")
    dt_out: float | None = option(None, help="output interval", unit="s", lo=0.0, hi=1e6,
                                  lo_open=True, metavar="S",
                                  default_text="the model's, dense enough not to alias")
    max_wall_s: float | None = option(None, help="stop the run after this much wall time",
                                      unit="s", lo=0.0, lo_open=True, metavar="S",
                                      default_text="no limit")

    def __post_init__(self):
        super().__post_init__()
        for name in ("step", "dt_out"):
            v = getattr(self, name)
            if v is not None and v > self.duration:
                raise OptionError(name, f"must be <= --duration ({self.duration:g} s), got {v:g}")


@dataclass(frozen=True)
class InitialState(Options):
    """Where a run starts (:func:`flexchain.sim.initial.initial_state`): link 1's angle, the
    joint rates of a rigid coast and the bend of every link."""

    theta1: float = option(0.0, help="initial angle of link 1 from the x axis", unit="rad",
                           lo=-1e3, hi=1e3)
    rates: tuple | None = option(None, help="initial joint rates theta_1'..theta_n' of a rigid "
                                 "coast", unit="rad/s", nargs="*", metavar="W", lo=-1e4, hi=1e4,
                                 default_text="0")
    amplitude: float | None = option(None, help="initial bend of every link", unit="m", lo=0.0,
                                     hi=1e3, metavar="A",
                                     default_text="1e-4 of the chain length")
