"""The native assumed-modes model behind the :class:`~flexchain.sim.base.Model` interface."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexchain.sim.base import METHOD_FIELDS, Model, register
from flexchain.sim.integrators import METHOD_NAMES
from flexchain.sim.modal import ModalResult
from flexchain.sim.modes import BASIS_NAMES as FAMILIES
from flexchain.sim.spinning import SPIN_RATE, refuse_spin_in_run
from flexchain.sim.options import InitialState, OptionError, Options, RunSpec, option
from flexchain.truth.chain import Chain

#: Largest modes per link the options accept: the shapes are accurate to N = 30 and beyond
#: (``sim.modes``), but above ~60 the mass matrix of every family is too ill-conditioned for
#: the eigen-solution to keep the rigid modes apart.
MAX_MODES = 60


def check_basis(name: str, value) -> str:
    """A family of :data:`flexchain.sim.modes.FAMILIES`, or a comma-separated one per link."""
    if not isinstance(value, str) or not value:
        raise OptionError(name, f"must be a family ({', '.join(FAMILIES)}) or one per link, "
                          f"comma-separated; got {value!r}")
    for fam in value.split(","):
        if fam.strip() not in FAMILIES:
            raise OptionError(name, f"must be a family ({', '.join(FAMILIES)}) or one per link, "
                              f"comma-separated; got {fam.strip()!r}")
    return ",".join(f.strip() for f in value.split(","))


@dataclass(frozen=True)
class AmmOptions(Options):
    """Options of the native assumed-modes model (:class:`AssumedModes`)."""

    basis: str = option("mass-augmented", help="assumed-mode family, or one per link "
                        "comma-separated (" + ", ".join(FAMILIES) + ")", kind=str,
                        check=check_basis, metavar="B")
    modes: int = option(5, help="elastic modes per link", kind=int, lo=1, hi=MAX_MODES,
                        metavar="N")
    stiffening: bool = option(False, help="geometric stiffening: second-order foreshortening "
                              "of each link", kind=bool)
    gravity: float = option(0.0, help="gravity along -y", unit="m/s^2", lo=-1e4, hi=1e4,
                            metavar="G")
    joint_damping: float = option(0.0, help="viscous damping of every joint",
                                  unit="N m s/rad", lo=0.0, hi=1e9, metavar="C")
    modal_damping: float = option(0.0, help="damping ratio of every elastic mode", lo=0.0,
                                  hi=10.0, metavar="Z")
    spin_rate: float = SPIN_RATE
    backend: str = option("numba", help="right-hand side: numba (compiled) or numpy",
                          kind=str, choices=("numba", "numpy"), metavar="NAME")
    loop: str = option("auto", help="time stepping: auto (the compiled loop where it applies), "
                       "compiled or python", kind=str, choices=("auto", "compiled", "python"),
                       metavar="NAME")


@register
class AssumedModes(Model):
    """The native large-articulation assumed-modes model (:mod:`flexchain.sim.amm.model`).

    Linearized at rest it is :func:`flexchain.sim.amm.linear.linearize` (the paper's eqs 42-47,
    n links), which equals the nonlinear model's Jacobian at rest (tested to round-off).
    """

    name = "amm"
    Options = AmmOptions
    methods = METHOD_NAMES
    stiffening = "stiffening"
    joints = True
    inputs = ("torque", "prescribe")
    method_fields = {"stages": ("gauss-legendre",), "newton": ("generalized-alpha",)}
    #: The ladder a trade study climbs: N per link for each basis (clamped-free is
    #: compared in the linear domain only: it adds a spurious frequency per pin).
    LADDER = {"linear": {"mass-augmented": (3, 5, 8, 12, 16, 20), "pinned-free": (3, 5, 8, 12),
                         "clamped-free": (3, 5, 8, 12)},
              "time": {"mass-augmented": (3, 5, 8, 12, 16), "pinned-free": (5, 8, 12)}}

    @classmethod
    def candidates(cls, domain: str = "linear") -> list[dict]:
        return [{"basis": b, "modes": n} for b, ns in cls.LADDER[domain].items() for n in ns]

    @classmethod
    def family(cls, options: dict) -> str:
        return f"{cls.name} {options.get('basis', AmmOptions.basis)}"

    def check_chain(self, chain: Chain) -> None:
        from flexchain.sim.amm.linear import ENDS
        if chain.ends not in ENDS:
            raise OptionError("ends", f"must be one of {', '.join(ENDS)} for the amm model (its "
                              f"rigid coordinates are the joint angles from a pinned or clamped "
                              f"base); got {chain.ends}")
        n_fam = len(self.options.basis.split(","))
        if n_fam not in (1, chain.n):
            raise OptionError("basis", f"must name one family or one per link ({chain.n}); "
                              f"got {n_fam}")

    def linearize(self, count: int | None = None, of_run: bool = False) -> ModalResult:
        from flexchain.sim.amm.linear import linearize
        o = self.options
        if o.gravity:
            raise OptionError("gravity", "must be 0 to linearize: the linearization is about "
                              "the chain at rest without gravity")
        if o.spin_rate:
            from flexchain.sim.amm.spin import linearize_spin
            res = linearize_spin(self.chain, o.spin_rate, basis=o.basis, n_modes=o.modes,
                                 stiffening=o.stiffening)
        else:
            res = linearize(self.chain, basis=o.basis, n_modes=o.modes)
        return res.keep(count, settings=self.settings())

    def linear_system(self):
        from flexchain.sim.amm.linear import linear_system
        o = self.options
        if o.spin_rate:
            raise OptionError("spin_rate", "must be 0 to export the linear system: the export "
                              "is the model at rest")
        ls = linear_system(self.chain, basis=o.basis, n_modes=o.modes)
        return ls.__class__(**{**ls.__dict__, "settings": {**self.settings(), **ls.settings}})

    def max_frequency(self) -> float:
        """The top of what a run rings at (rad/s): :func:`flexchain.sim.amm.linear.max_frequency`
        (the family's largest frequency; with joint springs, hubs or constraints, the
        linearized model's)."""
        from flexchain.sim.amm.joints import chain_bases
        from flexchain.sim.amm.linear import max_frequency
        return max_frequency(self.chain, chain_bases(self.chain, self.options.basis,
                                                     self.options.modes))

    def default_dt_out(self, run: RunSpec, method: str, step: float | None,
                       top: float) -> float:
        """Every step of generalized-alpha (it rings only below pi/h); otherwise a quarter of
        the period of the highest mode, ``top`` (rad/s: :meth:`max_frequency`), so that the
        record's Nyquist frequency is twice it."""
        if method == "generalized-alpha":
            return step
        return min(math.pi / (2.0 * top), run.duration / 16.0)

    def simulate(self, run: RunSpec = RunSpec(), initial: InitialState = InitialState(),
                 inputs=None):
        torque, prescribed = _callables(self.check_inputs(inputs), self.chain.n)
        return self._simulate(run, initial, self.options.basis, prescribed, torque)

    def simulate_driven(self, run: RunSpec, initial: InitialState, prescribed):
        """Rule 8: a driven joint clamps its link's root, so that link takes the clamped-free
        family (its frame is then the root tangent); the other links keep ``basis``."""
        prescribed = self.check_prescribed(prescribed)
        fams = self.options.basis.split(",")
        fams = fams * self.chain.n if len(fams) == 1 else fams
        fams = ["clamped-free" if f is not None else fam for f, fam in zip(prescribed, fams)]
        hist = self._simulate(run, initial, ",".join(fams), prescribed, None)
        p_idx = [i for i, f in enumerate(prescribed) if f is not None]
        return hist.with_updates(settings={"driven_basis": ",".join(fams)},
                                 signals={"drive_angle": hist.joint_angles[:, p_idx]})

    def _simulate(self, run: RunSpec, initial: InitialState, basis: str, prescribed, torque):
        from flexchain.sim.amm.simulate import default_step, simulate
        method = self.method(run)
        o = self.options
        refuse_spin_in_run(o)
        model = self if basis == o.basis else self.on_options(basis=basis)
        top = model.max_frequency()  # an eigensolve with enriched or constrained bases: once
        step = run.step
        if method == "generalized-alpha" and step is None:
            step = default_step(top, run.duration)
        dt_out = (run.dt_out if run.dt_out is not None
                  else model.default_dt_out(run, method, step, top))
        hist = simulate(self.chain, basis=basis, modes=o.modes, duration=run.duration,
                        integrator=method, step=step, rtol=run.rtol, atol=run.atol,
                        rho_inf=run.rho_inf, theta1=initial.theta1, rates=initial.rates,
                        amplitude=initial.amplitude, stiffening=o.stiffening, gravity=o.gravity,
                        joint_damping=o.joint_damping, modal_damping=o.modal_damping,
                        prescribed=prescribed, torque=torque, dt_out=dt_out, backend=o.backend,
                        max_wall_s=run.max_wall_s, loop=o.loop,
                        **{f: getattr(run, f) for f in METHOD_FIELDS if getattr(run, f) is not None})
        return hist.with_updates(settings={"max_frequency_rad_s": top,
                                           "model_frequencies_rad_s": model._folding_spectrum(
                                               run, method, step, dt_out, top)})

    def _folding_spectrum(self, run: RunSpec, method: str, step, dt_out,
                          top: float) -> list | None:
        """The spectrum (rule 9) where the record needs it: every step of a fixed step at
        which the integrator rings the highest mode (``top``, rad/s) above pi/h (its modes
        then fold)."""
        from flexchain.sim.integrators import get_method
        if step is None or dt_out > step * (1.0 + 1e-9):
            return None
        ring = get_method(method).ringing_frequencies([top], step=step,
                                                      rho_inf=run.rho_inf, stages=run.stages)
        return self.spectrum() if ring[0] > math.pi / step * (1.0 + 1e-9) else None

    def spectrum(self) -> list | None:
        """Rule 9: every elastic frequency of the model at rest (rad/s, ascending); None with
        gravity (no linearization about rest)."""
        if self.options.gravity:
            return None
        return self.linearize().frequencies.tolist()

    def on_options(self, **changes) -> "AssumedModes":
        """The same model of the same chain with some options changed."""
        return type(self)(self.chain, **{**self.options.to_dict(), **changes})


def _callables(inputs: dict, n: int):
    """Joint-input profiles -> the problem's torque callable and prescribed list."""
    torque = prescribed = None
    table = inputs.get("torque")
    if table:
        joints, profs = list(table), list(table.values())

        def torque(t, q, qd):
            tau = np.zeros(n)
            for j, p in zip(joints, profs):
                tau[j] = p(t)[0]
            return tau
    if inputs.get("prescribe"):
        prescribed = [inputs["prescribe"].get(j) for j in range(n)]
    return torque, prescribed
