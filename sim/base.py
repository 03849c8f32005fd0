"""The interface every model of the chain implements, and the registry of models.

In the manner of scipy's ``OdeSolver``: the base class states the contract rule by rule, each
model is one subclass, and the registry takes a name or a class.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

from flexchain.sim.modal import ModalResult
from flexchain.sim.options import InitialState, OptionError, Options, RunSpec, option_fields
from flexchain.truth.chain import Chain

__all__ = ["Model", "MODELS", "PUMPING_RHO_INF", "get_model", "register"]

#: Spectral radius at which a trade study runs a model with ``index3_pumping`` (0.99 removed
#: the floating frame's slow pumping in the 20 s fast coast of the README).
PUMPING_RHO_INF = 0.99
#: RunSpec fields that only some methods of some models take (None: not set).
METHOD_FIELDS = ("stages", "newton")


class Model(ABC):
    """A model of a :class:`~flexchain.truth.chain.Chain`.

    The contract, rule by rule:

    1. ``name`` is a class attribute: the model's key in :data:`MODELS` and the command line's
       ``--model`` value.
    2. ``Options`` is a frozen dataclass deriving from :class:`~flexchain.sim.options.Options`:
       every option with its type, default, unit and range (:func:`~flexchain.sim.options.option`),
       checked once when it is built.  There are no other options.
    3. ``methods`` lists the integrators :meth:`simulate` accepts, its default first; an empty
       tuple means the model has no time domain, and :meth:`simulate` says so.
       ``method_fields`` maps each method-specific RunSpec field (:data:`METHOD_FIELDS`) to
       the methods that take it on this model; :meth:`method` refuses it set for another.
    4. ``Model(chain, **options)`` builds the model: it checks the options (rule 2) and that the
       model can represent the chain (:meth:`check_chain`; a chain whose joints carry
       moments only if ``joints`` is True), raising
       :class:`~flexchain.truth.checks.OptionError` naming the option otherwise.  Building does
       no expensive work.
    5. :meth:`linearize` returns the model's natural frequencies at rest at the chain's
       reference angles (of the model as its time runs integrate it with ``of_run=True``) as a :class:`~flexchain.sim.modal.ModalResult` (the same fields for
       every model; ``settings`` holds :meth:`settings` and the coordinate count).
    6. :meth:`simulate` integrates from an :class:`~flexchain.sim.options.InitialState` with a
       :class:`~flexchain.sim.options.RunSpec` and returns a
       :class:`~flexchain.sim.history.TimeHistory` with the shared signal names (``modal`` for
       modal coordinates).  A run that fails returns what it computed with ``status`` saying
       when and why; it never raises for a failure of the integration.
    7. :meth:`settings` is a JSON-able dict of everything that defines the model beyond the chain.
    8. :meth:`simulate_driven` is :meth:`simulate` with prescribed joint motion: ``prescribed``
       holds one entry per joint, a callable ``f(t) -> (angle, rate, acceleration)`` (a servo
       that follows it exactly; :mod:`flexchain.sim.profiles`) or None (the joint is free).
       Joint 1's angle is link 1's from the x axis, joint i's (i >= 2) link i's relative to
       link i-1.  A driven joint holds its link's root tangent (a clamp that turns): models
       whose frames are not root tangents use root-tangent shapes on the driven link and say
       so in the history's ``settings["driven_basis"]``.  The history's ``signals`` carry
       ``drive_angle`` (n_driven columns, the profiles' angles).  A model that cannot drive a
       joint raises :class:`~flexchain.truth.checks.OptionError` (``prescribe``) naming it.
    9. :meth:`max_frequency` is the highest frequency the model can ring at (rad/s), or None
       where it does not know it; :meth:`simulate` records it in the history's settings as
       ``max_frequency_rad_s`` (identification checks the record's Nyquist frequency against
       it: :func:`flexchain.linearize.matching.record_band`).  A model that knows its whole
       linear spectrum at rest records it too, as ``model_frequencies_rad_s``: a record of
       every step of a fixed-step method then shows where each mode above its Nyquist
       frequency folds (:func:`flexchain.linearize.matching.folded_lines`).
    10. :meth:`candidates` lists the option sets a trade study compares (the model's own ladder
       of settings, coarse to fine within each family); ``stiffening`` says how the model
       carries the geometric stiffening of fast articulation: ``None`` (it does not),
       ``"inherent"`` (its kinematics are exact), or the name of the bool option that turns it
       on; ``index3_pumping`` marks a model whose index-3 constraints pump a period-two mode
       slowly at ``rho_inf = 1`` in fast coasts (a trade study then runs it at
       :data:`PUMPING_RHO_INF` and accounts for the frequency cost).
    """

    name: ClassVar[str]
    Options: ClassVar[type[Options]]
    methods: ClassVar[tuple[str, ...]] = ()
    #: True if the model represents joints that carry moments (springs, locks, joint masses and
    #: hub inertias, a hub or a clamped base); others refuse such chains (rule 4).
    joints: ClassVar[bool] = False
    #: The joint inputs :meth:`simulate` takes (``inputs=``): "torque" (joint torques of a
    #: time profile, :mod:`flexchain.sim.profiles`), "prescribe" (a joint angle that follows
    #: a profile exactly); others refuse them.
    inputs: ClassVar[tuple[str, ...]] = ()
    method_fields: ClassVar[dict[str, tuple[str, ...]]] = {}
    stiffening: ClassVar[str | None] = None
    index3_pumping: ClassVar[bool] = False

    @classmethod
    def candidates(cls, domain: str = "linear") -> list[dict]:
        """Option sets worth comparing in ``domain`` (``"linear"`` or ``"time"``), each a dict
        of :attr:`Options` fields; coarse to fine within a family (:meth:`family`).  Default:
        the model's defaults only."""
        return [{}] if domain == "linear" or cls.methods else []

    @classmethod
    def family(cls, options: dict) -> str:
        """The family an option set belongs to: within one family the settings form a ladder
        (more coordinates, smaller error, higher cost).  Default: the model itself."""
        return cls.name

    def stiffened(self, on: bool) -> "Model | None":
        """This model with geometric stiffening on (or, ``on=False``, without asking for it);
        None if it cannot carry stiffening.  A model whose stiffening is inherent is itself
        either way."""
        if self.stiffening is None:
            return None if on else self
        if self.stiffening == "inherent":
            return self
        return type(self)(self.chain, **{**self.options.to_dict(), self.stiffening: bool(on)})

    def __init__(self, chain: Chain, **options):
        if not isinstance(chain, Chain):
            raise OptionError("chain", f"must be a Chain, got {type(chain).__name__}")
        known = option_fields(self.Options)
        unknown = [k for k in options if k not in known]
        if unknown:
            raise OptionError(unknown[0], f"is not an option of the {self.name} model (its "
                              f"options: {', '.join(known) or 'none'})")
        self.chain = chain
        self.options = self.Options(**options)
        if not (self.joints or chain.moment_free):
            flag = "ends" if chain.inboard == "clamped" else (
                "joint" if any(not j.is_default for j in chain.joints) else "hub")
            raise OptionError(flag, f"is not represented by the {self.name} model: it models "
                              "moment-free pins (no joint springs, locks, joint masses or "
                              "inertias, hub or clamped base)")
        self.check_chain(chain)

    def on(self, chain: Chain) -> "Model":
        """The same model (same options) of another chain."""
        return type(self)(chain, **self.options.to_dict())

    def check_chain(self, chain: Chain) -> None:
        """Raise :class:`OptionError` if the model cannot represent ``chain`` (default: any)."""

    @abstractmethod
    def linearize(self, count: int | None = None, of_run: bool = False) -> ModalResult:
        """The lowest ``count`` elastic frequencies at rest (all the model has if None);
        ``of_run=True`` linearizes the model exactly as :meth:`simulate` integrates it (where
        a model's time runs use other settings, such as ANCF's softer axial stiffness)."""

    def simulate(self, run: RunSpec = RunSpec(), initial: InitialState = InitialState(),
                 inputs=None):
        """Integrate the model (rule 6); ``inputs`` are joint-input profiles
        (:meth:`check_inputs`), for the models whose :attr:`inputs` name them."""
        raise OptionError("model", f"{self.name} has no time domain (it is a linear model: "
                          "use linearize)")

    def simulate_driven(self, run: RunSpec, initial: InitialState, prescribed):
        """Integrate with prescribed joint motion (rule 8); default: the model cannot."""
        self.check_prescribed(prescribed)
        raise OptionError("prescribe", f"the {self.name} model has no prescribed joint motion")

    def check_prescribed(self, prescribed, joints=None) -> list:
        """``prescribed`` checked: one callable or None per joint, at least one callable, and
        only the joints (0-based) in ``joints`` driven where the model drives only those."""
        n = self.chain.n
        try:
            items = list(prescribed)
        except TypeError:
            raise OptionError("prescribe", f"must hold one entry per joint ({n}), callable or "
                              f"None; got {prescribed!r}") from None
        if len(items) != n or not all(f is None or callable(f) for f in items):
            raise OptionError("prescribe", f"must hold one entry per joint ({n}), a callable "
                              "t -> (angle, rate, acceleration) or None")
        if not any(f is not None for f in items):
            raise OptionError("prescribe", "drives no joint (every entry is None)")
        if joints is not None:
            bad = [i + 1 for i, f in enumerate(items) if f is not None and i not in joints]
            if bad:
                raise OptionError("prescribe", f"the {self.name} model drives only joint(s) "
                                  f"{', '.join(str(j + 1) for j in joints)}; got joint {bad[0]}")
        return items

    def check_inputs(self, inputs) -> dict:
        """``inputs`` as ``{kind: {joint (0-based): profile}}``, checked against
        :attr:`inputs` and the chain's joints; empty kinds dropped."""
        out = {}
        for kind, table in dict(inputs or {}).items():
            if not table:
                continue
            if kind not in ("torque", "prescribe"):
                raise OptionError("inputs", f"kinds are torque and prescribe; got {kind!r}")
            if kind not in self.inputs:
                raise OptionError(kind, f"is not an input of the {self.name} model (its inputs: "
                                  f"{', '.join(self.inputs) or 'none'})")
            for j, prof in table.items():
                if not (isinstance(j, int) and 0 <= j < self.chain.n) or not callable(prof):
                    raise OptionError(kind, f"joints are 1..{self.chain.n}, each with a profile; "
                                      f"got joint {j!r}")
            out[kind] = dict(table)
        both = set(out.get("torque", ())) & set(out.get("prescribe", ()))
        if both:
            raise OptionError("prescribe", f"joint {min(both) + 1} cannot be both driven by a "
                              "torque and prescribed")
        return out
    def max_frequency(self) -> float | None:
        """The highest frequency the model can ring at (rad/s; rule 9); None: not known (the
        integrator's own ceiling, such as generalized-alpha's pi/h, then bounds the band)."""
        return None

    def spectrum(self) -> list | None:
        """Every elastic natural frequency of the model at rest (rad/s, ascending; rule 9),
        or None where the model does not state it (the default)."""
        return None

    def linear_system(self):
        """The model at rest as :class:`~flexchain.sim.modal.LinearSystem` (joint torques in;
        tip position and joint angles out), where the model provides it."""
        raise OptionError("model", f"{self.name} does not export a linear system (amm does)")

    def settings(self) -> dict:
        """The options as a dict (rule 7)."""
        return {"model": self.name, **self.options.to_dict()}

    def _method(self, run: RunSpec) -> str:
        if not self.methods:
            return self.simulate(run)  # raises: no time domain
        if run.method is None:
            return self.methods[0]
        if run.method not in self.methods:
            raise OptionError("method", f"must be one of {', '.join(self.methods)} for the "
                              f"{self.name} model; got {run.method!r}")
        return run.method

    def method(self, run: RunSpec) -> str:
        """The integrator a run uses: ``run.method`` if this model has it, else its default;
        a method-specific field (:data:`METHOD_FIELDS`) set for a method that does not take it
        on this model (:attr:`method_fields`) is refused."""
        method = self._method(run)
        for field_ in METHOD_FIELDS:
            takers = self.method_fields.get(field_, ())
            if getattr(run, field_) is not None and method not in takers:
                where = (f"--integrator {' or '.join(takers)} of the {self.name} model" if takers
                         else f"no integrator of the {self.name} model")
                raise OptionError(field_, f"applies to {where}; this run is {method}")
        return method

    def __repr__(self) -> str:
        opts = ", ".join(f"{k}={v!r}" for k, v in self.options.to_dict().items())
        return f"{type(self).__name__}({self.chain.ends}, n={self.chain.n}, {opts})"


#: ``name -> Model subclass``; :func:`register` adds to it.
MODELS: dict[str, type[Model]] = {}


def register(cls: type[Model]) -> type[Model]:
    """Class decorator: put a model into :data:`MODELS` under its ``name``."""
    if not (isinstance(cls, type) and issubclass(cls, Model)) or not getattr(cls, "name", None):
        raise TypeError(f"register takes a Model subclass with a name, got {cls!r}")
    MODELS[cls.name] = cls
    return cls


def get_model(model) -> type[Model]:
    """The model class called ``model``, or ``model`` itself if it is a Model subclass."""
    if isinstance(model, type) and issubclass(model, Model):
        return model
    load_models()
    try:
        return MODELS[model]
    except (KeyError, TypeError):
        raise OptionError("model", f"must be one of {', '.join(sorted(MODELS))} or a Model "
                          f"subclass; got {model!r}") from None


def load_models() -> None:
    """Import the model modules, which register themselves (they import nothing heavy)."""
    from flexchain.sim import fe  # noqa: F401
    from flexchain.sim.amm import interface  # noqa: F401
    from flexchain.sim.exudyn import interface as _exudyn  # noqa: F401
