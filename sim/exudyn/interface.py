"""The Exudyn models (ANCF cables, floating frame) behind the
:class:`~flexchain.sim.base.Model` interface."""
from __future__ import annotations

from dataclasses import dataclass

from flexchain.sim.base import Model, register
from flexchain.sim.exudyn import ancf, ffrf
from flexchain.sim.exudyn import linear as exudyn_linear
from flexchain.sim.modal import ModalResult
from flexchain.sim.spinning import SPIN_RATE, refuse_spin_in_run
from flexchain.sim.options import InitialState, OptionError, Options, RunSpec, option

#: Fixed step of the Exudyn runs when the run gives none (s).
DEFAULT_STEP = 1e-3
#: Largest ANCF elements per link the options accept (a dense eigen-solution of 2 links x 256
#: elements already takes seconds; round-off, not the mesh, limits the accuracy beyond ~64).
MAX_ELEMENTS = 256
#: Largest floating-frame modes per link the options accept.
MAX_FFRF_MODES = 40

LINEAR_SOLVER = option("sparse", help="Exudyn's linear solver: sparse (Eigen's sparse LU) or "
                       "dense (Exudyn's dense LU)", kind=str, choices=("sparse", "dense"),
                       metavar="NAME")


class ExudynModel(Model):
    """What both Exudyn models share: Exudyn's generalized-alpha, a fixed step, every step
    recorded (the trapezoidal rule rings only below pi/h, so the record cannot alias)."""

    methods = ("generalized-alpha",)

    def simulate_driven(self, run: RunSpec, initial: InitialState, prescribed):
        """Rule 8: joint 1 only (a chain pinned at its base), see :func:`.ancf.simulate` and
        :func:`.ffrf.simulate`."""
        prescribed = self.check_prescribed(prescribed, joints=(0,))
        if self.chain.inboard != "pinned":
            raise OptionError("prescribe", f"the {self.name} model drives joint 1 only of a "
                              "chain pinned at its base")
        hist = self._simulate(run, initial, prescribed, {})
        return hist.with_updates(signals={"drive_angle": hist.joint_angles[:, :1]})

    def simulate(self, run: RunSpec = RunSpec(), initial: InitialState = InitialState(),
                 inputs=None):
        return self._simulate(run, initial, None, self.check_inputs(inputs))

    def step_settings(self, run: RunSpec) -> dict:
        self.method(run)  # only generalized-alpha
        return {"duration": run.duration, "step": DEFAULT_STEP if run.step is None else run.step,
                "rho_inf": run.rho_inf, "dt_out": run.dt_out,
                "linear_solver": self.options.linear_solver}


JOINT_DAMPING = option(0.0, help="viscous damping of every joint (time runs)", unit="N m s/rad",
                       lo=0.0, hi=1e9, metavar="C")


def _check_ffrf_basis(name: str, value) -> str:
    if not isinstance(value, str) or not all(f.strip() in ffrf.BASES for f in value.split(",")):
        raise OptionError(name, f"must be one of {', '.join(ffrf.BASES)}, or one per link "
                          f"comma-separated; got {value!r}")
    return ",".join(f.strip() for f in value.split(","))


@dataclass(frozen=True)
class AncfOptions(Options):
    """Options of the ANCF cable model (:class:`AncfCable`)."""

    elements: int = option(ancf.DEFAULT_ELEMENTS, help="ANCF elements per link", kind=int,
                           lo=1, hi=MAX_ELEMENTS, metavar="n")
    ea_ratio: float | None = option(None, help="axial stiffness EA = R EI/L^2", lo=0.0, hi=1e12,
                                    lo_open=True, metavar="R",
                                    default_text="1e9 to linearize, 1e7 for time runs")
    linear_solver: str = LINEAR_SOLVER
    spin_rate: float = SPIN_RATE
    joint_damping: float = JOINT_DAMPING


@register
class AncfCable(ExudynModel):
    """Exudyn ``ObjectANCFCable2D`` elements, pins as revolute joints (:mod:`.ancf`)."""

    name = "ancf"
    Options = AncfOptions
    joints = True
    inputs = ("torque",)

    stiffening = "inherent"  # the cable's kinematics are exact: its axial strain carries it
    #: Elements per link a trade study compares (the error falls like elements^-4).
    LADDER = (4, 8, 16, 32, 64)

    @classmethod
    def candidates(cls, domain: str = "linear") -> list[dict]:
        return [{"elements": e} for e in cls.LADDER]

    def ea_ratio(self, time_domain: bool) -> float:
        r = self.options.ea_ratio
        if r is not None:
            return r
        return ancf.DEFAULT_EA_RATIO_TIME if time_domain else ancf.DEFAULT_EA_RATIO

    def linearize(self, count: int | None = None, of_run: bool = False) -> ModalResult:
        if self.options.spin_rate:
            from flexchain.sim.exudyn.spin import linearize_ancf_spin
            res = linearize_ancf_spin(self.chain, self.options.spin_rate,
                                      elements=self.options.elements,
                                      ea_ratio=self.ea_ratio(of_run), count=count)
            return res.keep(settings=self.settings())
        res = exudyn_linear.linearize_ancf(self.chain, elements=self.options.elements,
                                           ea_ratio=self.ea_ratio(of_run), count=count)
        return res.keep(settings=self.settings())

    def _simulate(self, run: RunSpec, initial: InitialState, prescribed, inputs):
        refuse_spin_in_run(self.options)
        return ancf.simulate(self.chain, elements=self.options.elements,
                             ea_ratio=self.ea_ratio(True), theta1=initial.theta1,
                             rates=initial.rates, amplitude=initial.amplitude,
                             prescribed=prescribed, torques=inputs.get("torque"),
                             joint_damping=self.options.joint_damping, **self.step_settings(run))


@dataclass(frozen=True)
class FfrfOptions(Options):
    """Options of the floating-frame model (:class:`FloatingFrame`)."""

    basis: str = option(ffrf.DEFAULT_BASIS, help="shapes per link: " + ", ".join(ffrf.BASES)
                        + ", or one per link comma-separated", kind=str,
                        check=_check_ffrf_basis, metavar="B")
    modes: int = option(ffrf.DEFAULT_MODES, help="elastic shapes per link", kind=int, lo=1,
                        hi=MAX_FFRF_MODES, metavar="N")
    linear_solver: str = LINEAR_SOLVER
    spin_rate: float = SPIN_RATE
    joint_damping: float = JOINT_DAMPING


@register
class FloatingFrame(ExudynModel):
    """One Exudyn ``ObjectFFRFreducedOrder`` per link, built without a mesher (:mod:`.ffrf`)."""

    name = "ffrf"
    Options = FfrfOptions
    joints = True
    inputs = ("torque",)
    index3_pumping = True  # README: 4.8e-3 over a 20 s fast coast at rho_inf = 1
    #: ObjectFFRFreducedOrder's shapes are linear in the body frame: no centrifugal tension, so
    #: a spin linearization's status says so (README "The floating frame about a steady spin").
    stiffening = None
    #: (basis, modes per link) a trade study compares.
    LADDER = (("clamped-free-static", 4), ("clamped-free-static", 8), ("mass-augmented", 5),
              ("mass-augmented", 8))

    @classmethod
    def candidates(cls, domain: str = "linear") -> list[dict]:
        return [{"basis": b, "modes": n} for b, n in cls.LADDER]

    @classmethod
    def family(cls, options: dict) -> str:
        return f"{cls.name} {options.get('basis', ffrf.DEFAULT_BASIS)}"

    def check_chain(self, chain) -> None:
        n_fam = len(self.options.basis.split(","))
        if n_fam not in (1, chain.n):
            raise OptionError("basis", f"must name one family or one per link ({chain.n}); "
                              f"got {n_fam}")

    def linearize(self, count: int | None = None, of_run: bool = False) -> ModalResult:
        if self.options.spin_rate:
            from flexchain.sim.exudyn.spin import linearize_ffrf_spin
            res = linearize_ffrf_spin(self.chain, self.options.spin_rate,
                                      modes=self.options.modes, basis=self.options.basis,
                                      count=count)
            return res.keep(settings=self.settings())
        res = exudyn_linear.linearize_ffrf(self.chain, modes=self.options.modes,
                                           basis=self.options.basis, count=count)
        return res.keep(settings=self.settings())

    def _simulate(self, run: RunSpec, initial: InitialState, prescribed, inputs):
        refuse_spin_in_run(self.options)
        return ffrf.simulate(self.chain, modes=self.options.modes, basis=self.options.basis,
                             theta1=initial.theta1, rates=initial.rates,
                             amplitude=initial.amplitude, prescribed=prescribed,
                             torques=inputs.get("torque"),
                             joint_damping=self.options.joint_damping, **self.step_settings(run))
