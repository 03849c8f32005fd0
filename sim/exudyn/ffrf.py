"""The chain as Exudyn floating-frame bodies: one ``ObjectFFRFreducedOrder`` per link, in the plane.

Exudyn has no planar floating-frame object, and this model needs no mesher.  Each link is

* a *line of mesh nodes* on its undeformed axis (body frame x): node 0 at x = 0 and node 1
  at x = L carry the pins (and the tip mass), then Gauss-Legendre points along the link;
* a diagonal nodal mass matrix: ``rho * weight`` at every Gauss point (zero at the end
  nodes, the tip mass at node 1 of the last link).  With as many points as
  ``sim.modes.quadrature_points`` asks for, this quadrature integrates ``int rho |v|^2 dx``
  of the shapes to round-off, so the floating-frame inertia terms Exudyn derives from the
  point set (total mass, first and second moments, mode-rigid coupling, modal mass) are
  those of the Euler-Bernoulli link;
* a mode basis of transverse shapes in the body frame (body y; axial and z parts zero, so
  the link is axially rigid, as in the truth), handed with the masses and a (zero) nodal
  stiffness to ``FEMinterface``; ``ObjectFFRFreducedOrderInterface(...).AddObjectFFRFreducedOrder``
  forms the floating-frame terms.  The strain energy of the shapes lives in the beam's
  curvature, which a set of translational nodes cannot carry, so the reduced stiffness is set
  from the beam directly, ``int EI psi_i'' psi_j'' dx`` (:func:`link_basis`).

Mode families per link (``basis``), N = ``modes`` elastic shapes each, all from
:mod:`sim.modes` (the native model's shapes, so the two models can be compared set by set):

``clamped-free-static`` (default)
    N - 1 clamped-free (cantilever) eigenmodes plus the static tip-deflection mode (the
    deflection under a transverse tip force), whose span, together with the frame rotation,
    holds the initial bend of :mod:`sim.initial` exactly.  The frame is *not* the root
    tangent: see below.
``clamped-free``, ``pinned-free``, ``mass-augmented``, ``free-free``
    :data:`sim.modes.FAMILIES`, joint-relative (``psi = phi - phi(0)``, which changes only
    free-free shapes), ``mass-augmented`` with a tip mass equal to the mass outboard of the
    link.

The two clamped families' shapes have ``w(0) = w'(0) = 0``, so taken as they are they make
the frame the root tangent.  :func:`link_basis` moves the frame to the joint's
mean-rotation axis instead: ``psi_j - c_j x`` with no mass-weighted moment about the joint
(``int rho x psi dx = 0``, the property pinned-free modes have), re-diagonalised in their
span (M-orthonormal, K-orthogonal).  Frame rotation plus shapes span the same space, so the
linearized chain is unchanged (frequencies within 6e-13 of the root-tangent basis); only
the nonlinear model, at O(A^2), and its time integration change.

Why the frame moves, and what it measured, is in ``docs/exudyn.md``.

The frame node is a ``NodeRigidBodyRxyz``; its z translation and x, y rotations are held
by ``CoordinateConstraint``s, so each link keeps 3 rigid coordinates (x, y and the angle
about z, which has no Tait-Bryan singularity while the other two are zero).  The frame
origin is the link's joint end (x = 0; every shape vanishes there).  Pins are
``ObjectJointRevolute2D`` between ``MarkerSuperElementPosition`` markers on single mesh
nodes (end nodes 0 and 1), ground pins to a ground ``MarkerBodyPosition``.  Joint angles are
the frame angles: theta_1 = frame 1 from the ground x axis, theta_i = frame i minus frame
i-1.  No basis has root-tangent frames, so these differ from the root slopes (what the ANCF
model reports) by O(A / L): at t = 0 the clamped families' frames turn by 0.825 A / L_i.

Joints that carry moments (springs, locks, a clamped base, hub inertias, torque inputs) act
on ``MarkerSuperElementRigid`` markers of rigid end sections, four massless mesh nodes per
end (:func:`rigid_section_nodes`), with the items of :func:`system.moment_items` and
:func:`system.hub_items`; links next to such a joint take enriched bases (:func:`link_basis`)
and joint masses sit at x = L of the inboard link.  ``docs/exudyn.md`` has the measurements.

The model is the linear floating frame: no geometric stiffening (no foreshortening of the
shapes, a constant reduced stiffness), like the native assumed-modes model without it; about a
steady spin (:func:`flexchain.sim.exudyn.spin.linearize_ffrf_spin`) its status says so.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from flexchain.sim.exudyn import system as run
from flexchain.sim.history import MODAL_KEY, TimeHistory
from flexchain.sim.initial import default_amplitude, initial_state
from flexchain.sim.modes import FAMILIES, gauss_legendre, joint_shapes, link_modes, quadrature_points
from flexchain.truth.chain import Chain, Link

#: Every basis the floating-frame model takes: the default, then the native model's families.
BASES = ("clamped-free-static",) + FAMILIES
DEFAULT_BASIS = "clamped-free-static"
#: Default elastic shapes per link (first six chain frequencies within 3e-4 of the truth).
DEFAULT_MODES = 8
#: Families whose shapes have w'(0) = 0, so that their frame would be the root tangent: the
#: basis moves it to the joint's mean-rotation axis (:func:`link_basis`, module docstring).
_ROOT_TANGENT = ("clamped-free-static", "clamped-free")


def parse_basis(basis, n: int) -> tuple[str, ...]:
    """One family per link from ``"fam"``, ``"fam1,fam2,..."`` or a sequence."""
    if isinstance(basis, str):
        names = [b.strip() for b in basis.split(",")]
    else:
        names = [str(b) for b in basis]
    if len(names) == 1:
        names = names * n
    if len(names) != n:
        raise ValueError(f"basis: give one family or one per link ({n}), got {len(names)}")
    for b in names:
        if b not in BASES:
            raise ValueError(f"basis must be one of {', '.join(BASES)}; got {b!r}")
    return tuple(names)


@dataclass(frozen=True)
class LinkBasis:
    """The shapes of one floating-frame link on its mesh nodes.

    Attributes
    ----------
    family : str
    x : ndarray (nn,)
        Axial coordinates of the mesh nodes: 0 and L first, then the Gauss points.
    mass : ndarray (nn,)
        Nodal point masses (zero at the end nodes unless a tip mass sits at x = L).
    shapes : ndarray (nn, N)
        Transverse (body-y) displacement of each node in each shape, relative to the joint
        (zero at x = 0).
    stiffness : ndarray (N, N)
        Reduced stiffness ``int EI psi_i'' psi_j'' dx``.
    slopes : ndarray (2, N)
        ``psi'(0)`` and ``psi'(L)`` of each shape: the end sections' rotation relative to the
        frame (:func:`rigid_section_nodes`).
    """

    family: str
    x: np.ndarray
    mass: np.ndarray
    shapes: np.ndarray
    stiffness: np.ndarray
    slopes: np.ndarray

    @property
    def modes(self) -> int:
        return self.shapes.shape[1]


def link_basis(link: Link, family: str, modes: int, aug_mass: float = 0.0,
               tip_mass: float = 0.0, root_frame: bool = False,
               enrich: bool = False) -> LinkBasis:
    """The mesh nodes, nodal masses, shapes and reduced stiffness of one link.

    Parameters
    ----------
    link : Link
    family : str
        One of :data:`BASES`.
    modes : int
        Elastic shapes N >= 1 (for ``clamped-free-static``, N = 1 is the static mode alone).
    aug_mass : float
        Tip mass that defines the ``mass-augmented`` shapes (ignored by other families).
    tip_mass : float
        Physical point mass at x = L (the chain's tip mass, on the last link).
    root_frame : bool
        Keep a root-tangent family's frame at the root tangent (no move to the mean axis):
        for a link whose frame angle is driven, so that the drive clamps the root.
    enrich : bool
        Append the static shapes ``L (x/L)^p``, p = 2, 3 (p = 2 alone for
        ``clamped-free-static``, whose static mode already spans x^3 with it), for a link
        that a joint spring, lock or hub inertia loads with an end moment: every family has
        ``w''(L) = 0`` (pinned-free also ``w''(0) = 0``), so without them the frequencies
        converge only like 1/N (as :mod:`flexchain.sim.amm.joints` found for the native
        model).  The link then has N + 1 (or N + 2) shapes.

    Notes
    -----
    The shapes are those of :func:`sim.modes.link_modes`, joint-relative
    (:func:`sim.modes.joint_shapes`), on ``sim.modes.quadrature_points`` Gauss-Legendre
    points: the point masses ``rho w_k`` then integrate every product of shapes, and of
    shapes with 1 and x (the frame's rigid-body coupling), to round-off.  The static
    tip-deflection mode is ``s(x) = x^2 (3 L - x) / (6 EI)``; the reduced stiffness is
    ``sum_k w_k EI psi_i''(x_k) psi_j''(x_k)`` on the same points (exact: diag(omega^2) for
    the eigenmodes, ``phi_i(L)`` and ``L^3 / (3 EI)`` for the static mode).

    For the root-tangent families (``clamped-free-static``, ``clamped-free``) the shapes are
    then moved to the joint's mean-rotation frame, ``psi_j - c_j x`` with
    ``c_j = int rho x psi_j dx / int rho x^2 dx`` (no mass-weighted moment about the joint,
    as pinned-free modes have), and re-diagonalised by a Rayleigh-Ritz solve in their span
    (M-orthonormal, K-orthogonal).  Subtracting a rigid rotation leaves the curvature, hence
    the reduced stiffness of each coefficient set, unchanged, and together with the frame
    rotation the shapes span the same space as before: the linearized chain is the same.
    Why the frame must move: see the module docstring.
    """
    if family not in BASES:
        raise ValueError(f"basis must be one of {', '.join(BASES)}; got {family!r}")
    modes = run.check_positive_int("modes (per link)", modes)
    L, EI = link.length, link.EI
    static = family == "clamped-free-static"
    n_eig = modes - 1 if static else modes
    fam = "clamped-free" if static else family
    lm = link_modes(fam, link, max(n_eig, 1), tip_mass=aug_mass if fam == "mass-augmented" else 0.0)
    xg, wg = gauss_legendre(L, quadrature_points(float(lm.lam[-1])))
    x = np.concatenate([[0.0, L], xg])
    psi = joint_shapes(lm, x)[:, :n_eig]
    psi2 = lm.eval(xg, 2)[:, :n_eig]
    ends = np.array([0.0, L])
    slopes = lm.eval(ends, 1)[:, :n_eig]
    if static:
        psi = np.column_stack([psi, x ** 2 * (3 * L - x) / (6 * EI)])
        psi2 = np.column_stack([psi2, (L - xg) / EI])
        slopes = np.column_stack([slopes, ends * (2 * L - ends) / (2 * EI)])
    n_family = psi.shape[1]
    for p in (((2,) if static else (2, 3)) if enrich else ()):
        psi = np.column_stack([psi, L * (x / L) ** p])
        psi2 = np.column_stack([psi2, p * (p - 1) * (xg / L) ** (p - 2) / L])
        slopes = np.column_stack([slopes, p * (ends / L) ** (p - 1)])
    K = psi2.T @ (wg[:, None] * EI * psi2)
    mass = np.concatenate([[0.0, float(tip_mass)], link.rho * wg])
    move = family in _ROOT_TANGENT and not root_frame
    if move or enrich:
        m_link = link.rho * wg
        # the frame to the joint's mean-rotation axis: no mass-weighted moment of the shapes
        # (of all of them for root-tangent families, of the appended static shapes for the
        # others, whose frames are already where their family puts them)
        c = (xg * m_link) @ psi[2:] / ((xg * m_link) @ xg)
        if not move:
            c[:n_family] = 0.0
        psi, slopes = psi - np.outer(x, c), slopes - c[None, :]
        # Rayleigh-Ritz in the span: the same space, M-orthonormal and K-orthogonal shapes.
        # Orthonormalise by QR of the mass-weighted shapes, not by a Cholesky of their Gram
        # matrix: the static mode is nearly in the span of the cantilever modes (Gram
        # condition 1.6e10 at N = 8), and the Gram route leaves 7e-10 (N = 8) .. 2e-6 (N = 16)
        # of non-orthonormality where QR leaves 5e-13 .. 3e-11.
        R = np.linalg.qr(np.sqrt(m_link)[:, None] * psi[2:], mode="r")
        import scipy.linalg  # here, not at import: the CLI loads every model to build its flags
        T = scipy.linalg.solve_triangular(R, np.eye(psi.shape[1]))
        lam, V = np.linalg.eigh(T.T @ K @ T)
        # K-orthogonal by construction; diag(lam) rather than V^T (..) V keeps it symmetric
        # (the eigen-solution of the pinned chain reads one triangle: an asymmetry of 8e-13
        # put a rigid mode of a 3-link chain at -2.5e-14 of max omega^2, above 100 eps)
        psi, K, slopes = psi @ T @ V, np.diag(lam), slopes @ T @ V
    return LinkBasis(family=family, x=x, mass=mass, shapes=psi, stiffness=K, slopes=slopes)


@dataclass(frozen=True)
class FfrfModel:
    """A floating-frame model of a chain.

    Parameters
    ----------
    chain : Chain
    modes : int
        Elastic shapes per link (>= 1).
    basis : str or sequence of str
        A family of :data:`BASES`, or one per link (``"fam1,fam2"``).
    """

    chain: Chain
    modes: int = DEFAULT_MODES
    basis: str = DEFAULT_BASIS
    #: Links (0-based) whose root-tangent shapes keep the root tangent as frame (driven links).
    root_frames: tuple = ()

    def __post_init__(self):
        if not isinstance(self.chain, Chain):
            raise ValueError(f"chain must be a truth.chain.Chain, got {type(self.chain).__name__}")
        object.__setattr__(self, "modes", run.check_positive_int("modes (per link)", self.modes))
        families = parse_basis(self.basis, self.chain.n)
        object.__setattr__(self, "basis", ",".join(families) if len(set(families)) > 1 else families[0])

    @property
    def families(self) -> tuple[str, ...]:
        return parse_basis(self.basis, self.chain.n)

    def link_bases(self) -> list[LinkBasis]:
        """One :class:`LinkBasis` per link: joint masses at x = L of the inboard link, links
        next to a joint that carries a moment enriched (:func:`link_basis`)."""
        from flexchain.sim.amm.joints import moment_joints
        c = self.chain
        mj = moment_joints(c)
        mj[0] = mj[0] or c.inboard == "clamped"
        return [link_basis(lk, fam, self.modes, aug_mass=c.outboard_mass(i),
                           tip_mass=c.tip_mass if i == c.n - 1 else c.joints[i].m,
                           root_frame=i in self.root_frames, enrich=bool(mj[i] or mj[i + 1]))
                for i, (lk, fam) in enumerate(zip(c.links, self.families))]

    def settings(self) -> dict:
        return {"modes": self.modes, "basis": self.basis}


@dataclass(frozen=True)
class FfrfState:
    """Frame poses and rates and modal coordinates of every link.

    ``frames[i] = (x, y, angle)`` of frame i, ``frame_rates[i] = (vx, vy, omega)``,
    ``modal[i]`` the (N,) modal coordinates (their rates are zero: no elastic velocity).
    """

    frames: tuple
    frame_rates: tuple
    modal: tuple
    theta1: float = 0.0
    rates: tuple = ()
    amplitude: float = 0.0


def _perp(v):
    return np.array([-v[1], v[0]])


def _rot(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])


def initial_coordinates(model: FfrfModel, bases=None, theta1: float = 0.0, rates=None,
                        amplitude: float | None = None) -> FfrfState:
    """Map :func:`sim.initial.initial_state` onto frames and modal coordinates.

    Each link's bend ``w_i`` (read from the initial state in the link's own frame, whose
    axis is the root tangent) is fitted by mass-weighted least squares on the mesh nodes with
    the link's shapes plus a rigid rotation ``delta_i x`` about the joint; the frame takes
    that rotation (no basis has a root-tangent frame, see :func:`link_basis`), its origin is
    the joint.  Link i+1's joint is where the *fitted* link i puts its tip, so the pins hold
    exactly at t = 0.  For the default basis the fit is exact (the initial shape, the static
    mode, lies in the span of the shapes and the rotation), and the state differs from that
    of :mod:`sim.initial` only at second order in the frame's turn: with the clamped
    families the frame turns by ``delta_i = 0.825 A / L_i`` (``int xi w / int xi^2`` of the
    shared bend), and a frame turned by delta carrying ``w - delta x`` puts the points off
    by ~ delta w + x delta^2 / 2 axially and O(delta^3) transversely (measured 0.94 A^2 / L
    on 2 uniform links, 1.3 A^2 / L on 3: each link's offset moves the next joint).  Other
    bases differ from the shared state by their truncation residual as well.  Velocities:
    each link rotates rigidly about its inboard joint at Omega_i = theta_1' + ... +
    theta_i'; modal rates zero.
    """
    chain = model.chain
    bases = model.link_bases() if bases is None else bases
    if amplitude is None:
        amplitude = default_amplitude(chain)
    st = initial_state(chain, [b.x for b in bases], theta1=float(theta1), rates=rates,
                       amplitude=amplitude)
    joint = np.zeros(2)
    v_joint = np.zeros(2)
    frames, frame_rates, modal = [], [], []
    for i, (lk, b) in enumerate(zip(chain.links, bases)):
        a = st[i]["angle"]
        Om = st[i]["omega"]
        local = (st[i]["pos"] - st[i]["origin"]) @ _rot(a)  # rows: (x, w) in link frame
        w = local[:, 1]
        A = np.column_stack([b.shapes, b.x])
        sw = np.sqrt(b.mass)
        coef = np.linalg.lstsq(A * sw[:, None], w * sw, rcond=None)[0]
        q, delta = coef[:b.modes], coef[-1]
        ang = a + delta
        R = _rot(ang)
        origin = joint  # every shape vanishes at x = 0
        tip = origin + R @ np.array([lk.length, b.shapes[1] @ q])
        frames.append((float(origin[0]), float(origin[1]), float(ang)))
        frame_rates.append((float(v_joint[0]), float(v_joint[1]), float(Om)))
        modal.append(q)
        v_joint = v_joint + Om * _perp(tip - joint)
        joint = tip
    r_rates = tuple(np.zeros(chain.n) if rates is None else np.asarray(rates, float).ravel())
    return FfrfState(tuple(frames), tuple(frame_rates), tuple(modal), float(theta1), r_rates,
                     float(amplitude))


def reference_state(model: FfrfModel, bases=None) -> FfrfState:
    """The undeformed chain at rest, link 1 along x: the linearization point."""
    return initial_coordinates(model, bases, theta1=0.0, rates=None, amplitude=0.0)


#: Arm of the rigid-section nodes, as a fraction of the link length (any value gives the same
#: rotation: the section is rigid; see :func:`rigid_section_nodes`).
SECTION_ARM = 0.1


def rigid_section_nodes(basis: LinkBasis, length: float):
    """Four massless mesh nodes on each end section, and their displacement in every shape.

    ``MarkerSuperElementRigid`` needs interface nodes that are not on one line; the link's
    own nodes are.  An Euler-Bernoulli section stays plane and normal to the axis, so a
    point (x, y, z) of the section at x moves by ``(-y psi'(x), psi(x), 0)``: nodes at
    ``(x_e, +-d, 0)`` and ``(x_e, 0, +-d)``, weighted equally, have the end's displacement
    as their mean and, in the marker's rotation ``W^-1 sum w p~ u`` (its default, the
    "alternative approach"), exactly ``psi'(x_e)`` about z (and none about x and y).  They
    carry no mass, so they change nothing else.

    Returns
    -------
    positions : ndarray (8, 3)
        Nodes 0..3 on the root section (x = 0), 4..7 on the tip section (x = L).
    shapes : ndarray (24, N)
        Their (x, y, z) displacement per shape, node by node.
    """
    d = SECTION_ARM * length
    arms = np.array([[d, 0.0], [-d, 0.0], [0.0, d], [0.0, -d]])
    pos, psi = [], np.zeros((24, basis.modes))
    for e, x_e in enumerate((0.0, length)):
        for k, (y, z) in enumerate(arms):
            row = 3 * (4 * e + k)
            pos.append([x_e, y, z])
            psi[row] = -y * basis.slopes[e]
            psi[row + 1] = basis.shapes[e]
    return np.array(pos), psi


def _add_link(mbs, ii, basis: LinkBasis, frame, frame_rate, q0, sections: bool = False):
    """One ObjectFFRFreducedOrder from a LinkBasis, through FEMinterface; ``sections`` adds
    the :func:`rigid_section_nodes` after the link's own nodes."""
    import scipy.sparse  # only to hand Exudyn its matrices
    from exudyn.FEM import FEMinterface, ObjectFFRFreducedOrderInterface

    nn = len(basis.x)
    positions = np.column_stack([basis.x, np.zeros(nn), np.zeros(nn)])
    psi = np.zeros((3 * nn, basis.modes))
    psi[1::3, :] = basis.shapes
    mass = basis.mass
    if sections:
        extra, extra_psi = rigid_section_nodes(basis, float(basis.x[1]))
        positions, psi = np.vstack([positions, extra]), np.vstack([psi, extra_psi])
        mass = np.concatenate([mass, np.zeros(len(extra))])
    fem = FEMinterface()
    fem.nodes = {"Position": positions}
    fem.massMatrix = scipy.sparse.csr_matrix(scipy.sparse.diags(np.repeat(mass, 3)))
    fem.stiffnessMatrix = scipy.sparse.csr_matrix((3 * len(mass), 3 * len(mass)))
    fem.modeBasis = {"matrix": psi, "type": "NormalModes"}
    cms = ObjectFFRFreducedOrderInterface(fem, rigidBodyNodeType="NodeType.RotationRxyz",
                                          roundMassMatrix=0.0, roundStiffnessMatrix=0.0)
    cms.stiffnessMatrixReduced = basis.stiffness
    x, y, ang = frame
    c, s = math.cos(ang), math.sin(ang)
    out = cms.AddObjectFFRFreducedOrder(mbs, positionRef=[x, y, 0.0],
                                        rotationMatrixRef=[[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
                                        initialVelocity=[frame_rate[0], frame_rate[1], 0.0],
                                        initialAngularVelocity=[0.0, 0.0, frame_rate[2]])
    if np.any(q0):
        mbs.SetNodeParameter(out["nGenericODE2"], "initialCoordinates", list(map(float, q0)))
    return out


def build(model: FfrfModel, state: FfrfState | None = None, sensors: bool = False,
          bases=None, torques=(), joint_damping: float = 0.0) -> run.ExudynSystem:
    """A fresh, assembled Exudyn system of the floating-frame chain.

    Parameters
    ----------
    model : FfrfModel
    state : FfrfState, optional
        Frames and modal coordinates; default the undeformed chain at rest.  The values go
        into the node items, so re-assembling does not reset them.
    sensors : bool
        Add the sensors :func:`simulate` reads (tip position, frame and modal coordinates
        and rates, kinetic and potential energy of every link).
    bases : list of LinkBasis, optional
        Precomputed ``model.link_bases()``.
    torques : collection
        Joints (0-based, 0 the base) that take a torque input: they get a connector.
    joint_damping : float
        Viscous damping of every joint (N m s/rad), in the connectors.
    """
    exu, ii = run.import_exudyn()
    t0 = time.perf_counter()
    chain = model.chain
    bases = model.link_bases() if bases is None else bases
    state = reference_state(model, bases) if state is None else state
    SC, mbs = run.new_system()
    ground = mbs.AddObject(ii.ObjectGround())
    gnode = mbs.AddNode(ii.NodePointGround())
    m_ground_coord = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=gnode, coordinate=0))
    links = []
    # rigid end sections for the joints' moments
    sections = not chain.moment_free or bool(torques) or joint_damping > 0.0
    for i, b in enumerate(bases):
        d = _add_link(mbs, ii, b, state.frames[i], state.frame_rates[i], state.modal[i],
                      sections=sections)
        for c in (2, 3, 4):  # z, rotation about x, rotation about y: out of plane
            m = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=d["nRigidBody"], coordinate=c))
            mbs.AddObject(ii.CoordinateConstraint(markerNumbers=[m_ground_coord, m]))
        links.append(d)

    def end_marker(i, node):
        return mbs.AddMarker(ii.MarkerSuperElementPosition(bodyNumber=links[i]["oFFRFreducedOrder"],
                                                           meshNodeNumbers=[node], weightingFactors=[1.0]))

    def end_position(i, node):
        x, y, ang = state.frames[i]
        b = bases[i]
        return np.array([x, y]) + _rot(ang) @ np.array([b.x[node], b.shapes[node] @ state.modal[i]])

    def ground_pin(i, node):
        p = end_position(i, node)
        mg = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=ground, localPosition=[p[0], p[1], 0.0]))
        return mbs.AddObject(ii.ObjectJointRevolute2D(markerNumbers=[mg, end_marker(i, node)]))

    joints = []
    if chain.inboard in ("pinned", "clamped"):
        joints.append(ground_pin(0, 0))
    for i in range(chain.n - 1):
        joints.append(mbs.AddObject(ii.ObjectJointRevolute2D(markerNumbers=[end_marker(i, 1),
                                                                             end_marker(i + 1, 0)])))
    if chain.outboard == "pinned":
        joints.append(ground_pin(chain.n - 1, 1))
    springs, hubs = ({}, {}) if not sections else _joint_items(
        mbs, ii, chain, ground, links, bases, state, end_position, torques, joint_damping)

    sens = {}
    if sensors:
        ovt = exu.OutputVariableType

        def add(item):
            return mbs.AddSensor(item)

        sens["tip"] = add(ii.SensorSuperElement(bodyNumber=links[-1]["oFFRFreducedOrder"], meshNodeNumber=1,
                                                outputVariableType=ovt.Position, storeInternal=True,
                                                writeToFile=False))
        for i, d in enumerate(links):
            for tag, node, var in (("frame", d["nRigidBody"], ovt.CoordinatesTotal),
                                   ("frame_t", d["nRigidBody"], ovt.Coordinates_t),
                                   ("modal", d["nGenericODE2"], ovt.Coordinates),
                                   ("modal_t", d["nGenericODE2"], ovt.Coordinates_t)):
                sens[f"{tag}{i}"] = add(ii.SensorNode(nodeNumber=node, outputVariableType=var,
                                                      storeInternal=True, writeToFile=False))
            for tag, var in (("ke", ovt.KineticEnergy), ("pe", ovt.PotentialEnergy)):
                sens[f"{tag}{i}"] = add(ii.SensorBody(bodyNumber=d["oFFRFreducedOrder"], outputVariableType=var,
                                                      storeInternal=True, writeToFile=False))
        sens.update(run.spring_sensors(mbs, ii, springs))
        for j, h in hubs.items():
            sens[f"hub_ke{j}"] = add(ii.SensorBody(bodyNumber=h["body"], outputVariableType=ovt.KineticEnergy,
                                                   storeInternal=True, writeToFile=False))
    mbs.Assemble()
    layout = {"ground": ground, "links": links, "joints": joints, "sensors": sens,
              "modes": [b.modes for b in bases], "springs": springs, "hubs": hubs,
              "root_slopes": [b.slopes[0] for b in bases]}
    return run.ExudynSystem(SC=SC, mbs=mbs, model="ffrf", chain=chain, settings=model.settings(),
                            # no stiff term acts on coordinates of size L (the reduced
                            # stiffness multiplies modal coordinates ~ A): Exudyn's own
                            # absolute tolerance, 1e-10, is above the round-off floor
                            layout=layout, residual_scale=0.0,
                            wall_build=time.perf_counter() - t0)


def _joint_items(mbs, ii, chain, ground, links, bases, state, end_position, torques, damping):
    """Springs, locks and hubs on ``MarkerSuperElementRigid`` markers of the rigid end
    sections (:func:`rigid_section_nodes`), with :func:`system.moment_items` and
    :func:`system.hub_items`; joint masses are in the link bases (:meth:`FfrfModel.link_bases`).
    """
    def section(i, end):
        first = len(bases[i].x) + 4 * end
        return mbs.AddMarker(ii.MarkerSuperElementRigid(
            bodyNumber=links[i]["oFFRFreducedOrder"], meshNodeNumbers=list(range(first, first + 4)),
            weightingFactors=[0.25] * 4))

    def inboard(j):
        if j == 0:
            p = end_position(0, 0)
            return mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=ground,
                                                    localPosition=[p[0], p[1], 0.0]))
        return section(j - 1, 1)

    def root_pose(j):
        x, y, ang = state.frames[j]
        return ((x, y, ang + float(bases[j].slopes[0] @ state.modal[j])), state.frame_rates[j])

    springs = run.moment_items(mbs, ii, chain, [state.theta1] + list(chain.theta), inboard,
                               lambda j: section(j, 0), torques, damping)
    return springs, run.hub_items(mbs, ii, chain, lambda j: section(j, 0), root_pose)


def convert(system: run.ExudynSystem, record: run.RunRecord, step: run.StepSettings,
            theta1: float) -> TimeHistory:
    """Sensor records of a floating-frame run -> :class:`TimeHistory` (joint angles = frames)."""
    chain = system.chain
    n = chain.n
    tags = ("frame", "frame_t", "modal", "modal_t", "ke", "pe")
    names = ["tip"] + [f"{tag}{i}" for i in range(n) for tag in tags]
    t, vals = run.sensor_series(record, names)
    tip = vals[0][:, :2]
    per = {(tag, i): vals[1 + i * len(tags) + k] for i in range(n) for k, tag in enumerate(tags)}
    frames = [per[("frame", i)] for i in range(n)]
    absolute = np.column_stack([f[:, 5] for f in frames])
    joint = run.unwrap_relative(absolute, chain, theta1) if len(t) else absolute
    q = np.hstack([np.column_stack([per[("frame", i)][:, [0, 1, 5]], per[("modal", i)]]) for i in range(n)])
    qd = np.hstack([np.column_stack([per[("frame_t", i)][:, [0, 1, 5]], per[("modal_t", i)]])
                    for i in range(n)])
    ke = sum(per[("ke", i)][:, 0] for i in range(n))
    hub_names = [k for k in system.layout["sensors"] if k.startswith("hub_ke")]
    if hub_names:
        ke = ke + sum(v[:len(t), 0] for v in run.sensor_series(record, hub_names)[1])
    pe = sum(per[("pe", i)][:, 0] for i in range(n)) + run.spring_energy(system, record, len(t))
    roots = absolute + np.column_stack([per[("modal", i)] @ s0 for i, s0
                                        in enumerate(system.layout["root_slopes"])])
    signals = {MODAL_KEY: np.hstack([per[("modal", i)] for i in range(n)]),
               "kinetic_energy": ke, "potential_energy": pe,
               "root_angles": run.unwrap_relative(roots, chain, theta1) if len(t) else roots}
    return run.history(system, record, step, t=t, joint_angles=joint, tip=tip, energy=ke + pe,
                       q=q, qd=qd, signals=signals, extra_settings={"angles": "frame"})


def simulate(chain: Chain, *, modes: int = DEFAULT_MODES, basis: str = DEFAULT_BASIS,
             rates=None, theta1: float = 0.0,
             amplitude: float | None = None, duration: float, step: float, rho_inf: float = 1.0,
             dt_out: float | None = None, linear_solver: str = "sparse",
             prescribed=None, torques: dict | None = None,
             joint_damping: float = 0.0) -> TimeHistory:
    """Torque-free motion of the floating-frame chain from the shared initial state.

    Parameters
    ----------
    chain : Chain
    modes, basis
        As :class:`FfrfModel`.
    rates : array (n,), optional
        Initial joint rates (rad/s); zero by default.
    theta1 : float
        Initial orientation of link 1 (rad).
    amplitude : float, optional
        Elastic perturbation A (m); default 1e-4 of the chain length.
    duration, step : float
        Simulated time and fixed step (s).
    rho_inf : float
        Generalized-alpha spectral radius in [0, 1].
    dt_out : float, optional
        Output interval (s), rounded to a whole number of steps; every step by default.
    linear_solver : {"sparse", "dense"}
    prescribed : sequence, optional
        One entry per joint, only the first a callable ``f(t) -> (angle, rate, acc)``: link
        1's frame angle (node coordinate 5, rotation about z) follows it through a
        ``CoordinateConstraint`` with an offset user function.  Link 1 then takes
        root-tangent shapes (its family if that is ``clamped-free-static`` or
        ``clamped-free``, else ``clamped-free``; ``root_frames``), so the drive clamps its
        root; ``theta1`` and the first rate are the profile's at t = 0.
    torques : dict, optional
        ``{joint (0-based, 0 the base): profile}``: joint torques (N m) of
        :mod:`flexchain.sim.profiles` profiles, positive turning the outboard link forward.
    joint_damping : float
        Viscous damping of every joint (N m s/rad), in the torsional connectors.

    Returns
    -------
    TimeHistory
        ``model="ffrf"``; ``q``/``qd`` hold per link (x, y, angle, modal coordinates) of
        the frame; ``energy`` is Exudyn's kinetic plus potential energy of the bodies.
    """
    run.check_locks_unbent(chain, amplitude)
    drive = run.driven_joint1(chain, prescribed)
    if drive is not None:
        theta1, rates = run.drive_start(chain, drive, rates)
        fams = list(parse_basis(basis, chain.n))
        fams[0] = fams[0] if fams[0] in _ROOT_TANGENT else "clamped-free"
        basis = ",".join(fams)
    model = FfrfModel(chain, modes=modes, basis=basis, root_frames=(0,) if drive else ())
    step_settings = run.StepSettings.from_dt_out(duration=duration, step=step, rho_inf=rho_inf,
                                                 dt_out=dt_out, linear_solver=linear_solver)
    bases = model.link_bases()
    state = initial_coordinates(model, bases, theta1=theta1, rates=rates, amplitude=amplitude)
    run.check_tip_at_rest(chain, _tip_velocity(state, bases[-1]), state.rates)
    torques = dict(torques or {})
    system = build(model, state, sensors=True, bases=bases, torques=torques,
                   joint_damping=joint_damping)
    run.torque_inputs(system, torques)
    if drive is not None:
        _, ii = run.import_exudyn()
        ang0 = state.frames[0][2]  # the reference rotation: the constraint acts on the change
        run.drive_coordinate(system.mbs, ii, system.layout["links"][0]["nRigidBody"], 5,
                             lambda t: drive(t)[0] - ang0)
        system.mbs.Assemble()
    hist = run.run_and_convert(system, step_settings, convert, state)
    return hist if drive is None else hist.with_updates(settings={"driven_basis": model.basis})


def _tip_velocity(state: FfrfState, basis: LinkBasis) -> np.ndarray:
    """Initial velocity of the outboard tip (mesh node 1 of the last link)."""
    x, y, ang = state.frames[-1]
    vx, vy, om = state.frame_rates[-1]
    rel = _rot(ang) @ np.array([basis.x[1], basis.shapes[1] @ state.modal[-1]])
    return np.array([vx, vy]) + om * _perp(rel)
