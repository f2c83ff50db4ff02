"""Collision model of the robot in its cell (Pinocchio geometry model, coal distances), and the proof.

**Robot parts** (:mod:`weldopt.planning.cell.parts`, generated from the modified-DH rows, as :mod:`weldopt.viewer.scene` draws
them): ``base`` (the pedestal below frame 0, a cylinder), ``link{i}`` (a capsule of radius
:data:`LINK_RADIUS` between the origins of frames ``i-1`` and ``i``, on joint ``i-1``; only where
they are apart), ``joint{i}`` (the housing of joint ``i``, a capsule on ``z_i``) and ``torch``
(a capsule along the tool axis, from the flange, or from ``TORCH_LENGTH`` behind the TCP for a
short tool, to ``stickout + radius`` before the TCP). A joint for which the robot gives its own
shapes (:attr:`Robot.link_shapes`: a robot file's ``collision`` capsules or a URDF's
``<collision>`` elements) carries those instead of the generated ``joint{i}`` and ``link{i+1}``.

**Pairs checked**: every robot part against every body (the plate or workpiece and every
obstacle); and the torch against the parts carried by joints 0-2 (``base``, ``link1..3``,
``joint1..2``: the torch folding back onto the arm). Parts that share a joint or sit on
neighbouring joints (the wrist housings, the forearm and the torch) are never checked
against each other: their capsules touch by construction.

**With a positioner** (``cell.positioner``) a configuration is the stacked ``x = (q1..q6,
e1..en)`` (:attr:`CollisionModel.dof` ``= 6 + n`` columns, 6 without): the bodies with
``on_positioner`` and each axis' shapes (``positioner <name>/<axis>``) move with the axes
(:mod:`weldopt.planning.cell.carried`). Pairs added: every robot part against each of them (as
against any body), and each of them against every fixed body (a swinging part must not hit a
fixed obstacle); never a carried body against the positioner's own links (attached by design),
nor two of the positioner's links, nor two carried bodies. The torch's stickout is exempt from
a carried workpiece as from a fixed one (the torch capsule ends before it). The motion bound
below gains the axes' levers (:func:`~weldopt.planning.cell.carried.axis_levers`); a pair of a
robot part and a moving body adds both sides' bounds.

**The proof between samples** (:func:`check_motion`). For a point ``x`` of a part carried by
joint ``i``, a rotation ``dθ_j`` of joint ``j <= i`` moves it by at most
``|dθ_j| * |x - o_j|``, and ``|x - o_j| <= L_ij``, the sum of the link lengths from ``o_j`` to
``o_i`` plus the part's reach from ``o_i`` (its farthest segment point plus its radius): a bound
that holds in every configuration. Within ``dt/2`` of sample ``k`` the joint turns by at most
``|qd_j(k)| dt/2 + a_j dt²/8`` (``a_j`` the acceleration limit, which the verified
trajectory respects). So every configuration between two samples is within
``δ_p(k) = Σ_j L_pj (|qd_j(k)| dt/2 + a_j dt²/8)`` of the nearest sample for every point of
part ``p``, and the distance there is at least ``d_p(k) - δ_p(k)`` (``δ`` of both parts for a
robot-robot pair). The interval from sample ``k`` to ``k+1`` is proven for a pair when
``d_p - δ_p >= margin`` at both ends; where it is not (both sampled distances above the margin),
:mod:`weldopt.planning.cell.proof` bisects it with the cubic Hermite interpolation before
refusing (bounded work; refused only for a confirmed distance or a limit reached). Nothing
thinner than the margin slips between two samples.
"""

from __future__ import annotations

import functools
import math
import operator
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from weldopt.errors import Infeasible, InputError
from weldopt.kinematics.link_shapes import LinkShape
from weldopt.kinematics.mdh import mdh_transform
from weldopt.planning.cell.carried import (
    carried_levers,
    fixed_and_carried,
    moving_bodies,
    positioner_model,
    stacked_configuration,
    stacked_limits,
)
from weldopt.planning.cell.culled import culled_distances, nearest
from weldopt.planning.cell.gradients import pair_gradients
from weldopt.planning.cell.mesh_cull import MeshCull, add_proxies, cull_data, placeholder
from weldopt.planning.cell.parts import LINK_RADIUS, robot_parts
from weldopt.planning.cell.solid import SolidPairs, check_cell_triangles, solid_pairs

if TYPE_CHECKING:
    from weldopt.kinematics.limits import JointLimits
    from weldopt.kinematics.positioner import AxisShape, Positioner
    from weldopt.kinematics.robot import Robot
    from weldopt.planning.cell.bodies import Body, Cell

__all__ = [
    "LINK_RADIUS",
    "CollisionModel",
    "Clearance",
    "CollisionFound",
    "build_collision_model",
    "check_motion",
]

GJK_TOLERANCE = 1e-10
"""coal's GJK tolerance [m] for every pair: distances good to about this (the default, 1e-6 m,
moves a distance by up to a micrometre, enough to spoil a finite-difference gradient check); no
slower here (2,000 configurations × 34 pairs: 0.34 s either way)."""

_R = TypeVar("_R")


FLOOR_SLACK_M = 1e-6
"""Beyond :meth:`CollisionModel.min_distance`'s floor [m], a mesh pair is still computed exactly
(its box's distance and its own are coal's, each good to ``GJK_TOLERANCE``: far less)."""


class CollisionFound(Infeasible):
    """A sample (or the motion between two samples) is closer to a body than the margin."""


@dataclass
class CollisionModel:
    """The robot's parts and the cell's bodies as a Pinocchio geometry model.

    Attributes:
        robot: The robot.
        margin: Required clearance [m].
        part_names: The robot parts, in order.
        body_names: The bodies, in order: the fixed ones, then those the positioner moves (the
            carried bodies, then its links ``positioner <name>/<axis>``).
        pairs: ``(P, 2)`` for each checked pair: the robot part index (or ``-1 - i`` for the
            moving body ``i`` of ``body_names``), and the body index (``>= 0``) or ``-1 - j``
            for robot part ``j``.
        levers: ``(n_parts, dof)`` the bounds ``L_pj`` [m] of the motion argument (zero in the
            positioner's columns).
        geom_model: Pinocchio's geometry model (robot parts, then bodies).
        _geom_data: Its data (without mesh bodies; with them the cull's, see :attr:`geom_data`).
        data: The data of :attr:`pin_model`.
        pin_model: The Pinocchio model the parts hang on: the robot's, or with a positioner a
            copy with its axes as joints after the arm's (configuration ``x``).
        limits: The stacked limits ``(dof,)`` (the arm's, then the axes').
        body_levers: ``(n_bodies, dof)`` the bodies' levers (zero for a fixed body and in the
            arm's columns).
        dof: The configuration's columns: 6, or ``6 + n`` with a positioner.
        positioner: The cell's positioner, or ``None``.
        solids: The closed meshes' pairs with robot parts (a part inside: minus its distance
            to the surface; for a convex mesh given its hull, minus its penetration depth).
        mesh_bodies: ``(name, "solid" | "surface", triangles)`` of each mesh body.
        cull: The mesh pairs' box proxies (:mod:`~weldopt.planning.cell.mesh_cull`), or ``None``.
    """

    robot: Robot
    margin: float
    part_names: tuple[str, ...]
    body_names: tuple[str, ...]
    pairs: np.ndarray
    levers: np.ndarray
    geom_model: Any
    _geom_data: Any
    data: Any
    pin_model: Any
    limits: JointLimits
    body_levers: np.ndarray
    dof: int = 6
    positioner: Positioner | None = None
    solids: tuple[SolidPairs, ...] = ()
    mesh_bodies: tuple[tuple[str, str, int], ...] = ()
    cull: MeshCull | None = None

    @functools.cached_property
    def _results(self) -> list[Any]:
        """The Python proxies of the geometry data's results (a model without meshes)."""
        return (
            []
            if self.cull is not None
            else list(self._geom_data.distanceResults)[: len(self.pairs)]
        )

    @property
    def geom_data(self) -> Any:
        """The geometry data computing every model pair exactly (every mesh's tree built first)."""
        return self._geom_data if self.cull is None else self.cull.exact_data()

    @property
    def mesh_trees(self) -> tuple[str, ...]:
        """The mesh bodies whose exact geometry (a tree, or a hull) is built so far, in that order."""
        if self.cull is None:
            return ()
        return tuple(n.removeprefix("body:") for n in self.cull.trees_built)

    @property
    def mesh_hulls(self) -> tuple[str, ...]:
        """Those of :attr:`mesh_trees` given their convex hull instead (closed convex meshes)."""
        if self.cull is None:
            return ()
        return tuple(n.removeprefix("body:") for n in self.cull.hulls)

    def configurations(self, x: np.ndarray, what: str = "the collision check") -> np.ndarray:
        """``x`` as ``(K, dof)``; an :class:`InputError` naming ``what`` when its columns do not fit."""
        return stacked_configuration(x, self.dof, self.positioner, what)

    def distances(self, q: np.ndarray) -> np.ndarray:
        """``(K, P)`` signed distances [m] of every checked pair at each configuration ``(K, dof)``."""
        q = self.configurations(q)
        return self._with_trees(lambda: self._distances(q))

    def _with_trees(self, compute: Callable[[], _R]) -> _R:
        """``compute()``, again after each mesh tree it needs is built (``MeshCull.until_built``)."""
        return compute() if self.cull is None else self.cull.until_built(compute)

    def min_distance(self, x: np.ndarray, floor: float) -> float:
        """The smallest of :meth:`distances` at one configuration ``x`` where it is in ``[0, floor)``.

        Where it is at least ``floor``, some value ``>= floor`` (a lower bound); where it is
        below 0 (an overlap), some value below 0: so ``min_distance(x, floor) >= t`` exactly
        when ``distances(x).min() >= t``, for every ``0 < t <= floor`` (OMPL's state checks,
        which only compare with such thresholds). A mesh pair's own distance is then
        computed only where its proxy is nearer than ``floor`` (plus :data:`FLOOR_SLACK_M`, the
        proxy's and the mesh's distances being coal's, each good to :data:`GJK_TOLERANCE`) and
        than every other pair, and a mesh without its tree is first bounded by its cells
        (:meth:`~weldopt.planning.cell.mesh_cull.MeshCull.cells_bound`).

        Args:
            x: ``(dof,)`` (or ``(1, dof)``) the configuration.
            floor: [m].
        """
        q = self.configurations(x)
        cull = self.cull
        if cull is None or cull.settled:
            return float(self._distances(q).min())
        limit = min(float(floor) + FLOOR_SLACK_M, cull.distance)
        return cull.until_built(lambda: self._nearest(q, limit))

    def _nearest(self, q: np.ndarray, limit: float) -> float:
        """:meth:`min_distance` of the one configuration ``q`` ``(1, dof)`` with meshes (not settled)."""
        assert self.cull is not None
        return nearest(
            self.pin_model,
            self.data,
            self.geom_model,
            self.cull,
            q,
            limit,
            FLOOR_SLACK_M,
            lambda near: float(self._distances(q, near, True).min()),
        )

    def _distances(
        self, q: np.ndarray, limit: float | None = None, decide: bool = False
    ) -> np.ndarray:
        """:meth:`distances`; a mesh pair exact only below ``limit`` (the cull's by default).

        ``decide``: a mesh without its tree may be bounded by its cells instead
        (:meth:`~weldopt.planning.cell.mesh_cull.MeshCull.cells_bound`, :meth:`min_distance`).
        """
        import pinocchio as pin

        model, data, gm, gd = self.pin_model, self.data, self.geom_model, self._geom_data
        P = len(self.pairs)
        cull = self.cull
        # the results' Python proxies, made once: they read the live results of every call
        # (iterating gd.distanceResults anew costs more per sample than coal's distances)
        read = self._results
        if cull is not None and cull.settled:  # every mesh its hull: each pair as a primitive's
            gd, read = cull.full, cull.full_results[:P]
            cull = None
        if cull is not None:  # a mesh pair's own distance only near its proxy
            limit = cull.distance if limit is None else limit
            return culled_distances(model, data, gm, cull, self.solids, P, q, limit, decide)
        out = np.empty((len(q), P))
        for k in range(len(q)):
            pin.computeDistances(model, data, gm, gd, q[k])
            out[k] = [r.min_distance for r in read]
        return out

    def distance_gradients(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distances of every checked pair and their gradients in the joints.

        From coal's witness points ``w1``, ``w2`` (world, here frame 0) and the unit vector
        ``n`` from ``w1`` to ``w2`` (coal's normal when the shapes touch or overlap): moving a
        witness point by ``δ`` changes the distance by ``-n·δ`` on shape 1 and ``+n·δ`` on
        shape 2, and a point ``w`` fixed to joint ``i`` moves by ``J_v dq + (J_ω dq) × (w - o_i)``
        (the joint Jacobian in the world-aligned frame at the joint origin ``o_i``). A body the
        positioner moves hangs on its axes' joints: a revolute axis ``k`` moves its witness
        point by ``(a_k × (w - o_k)) de_k`` (``a_k`` the axis' direction, ``o_k`` a point of its
        line, in frame 0 at that configuration), a prismatic one by ``a_k de_k``. The
        gradient is exact where the witness points are unique (a smooth part of both
        surfaces); the test checks it against finite differences of coal's distances.

        Args:
            q: ``(K, dof)`` configurations [rad, or m for a prismatic axis].

        Returns:
            ``(d, G)``: ``(K, P)`` distances [m] and ``(K, P, dof)`` gradients ``∂d/∂x``.
        """
        q = self.configurations(q)
        return self._with_trees(
            lambda: pair_gradients(
                self.pin_model,
                self.data,
                self.geom_model,
                self._geom_data,
                self.cull,
                len(self.pairs),
                q,
            )
        )

    def witness_points(self, x: np.ndarray, p: int) -> tuple[np.ndarray, np.ndarray, float]:
        """The nearest points of pair ``p`` at one configuration ``x`` ``(dof,)``.

        Returns:
            ``(on the first side (3,), on the second (3,), distance)`` [m, frame 0], the sides
            as :meth:`pair_name` names them.
        """
        import pinocchio as pin

        p = operator.index(p)  # a numpy integer too (Pinocchio's vectors take only an int)
        xk = self.configurations(x)[0]
        gd = self._geom_data
        if self.cull is not None:  # the pair's meshes on their trees
            self.cull.build_for([p])
            gd = self.cull.full
        pin.computeDistances(self.pin_model, self.data, self.geom_model, gd, xk)
        r = gd.distanceResults[p]
        a, b = np.array(r.getNearestPoint1()), np.array(r.getNearestPoint2())
        side = int(self.pairs[p, 0])  # its geometry object: the parts first, then the bodies
        obj = side if side >= 0 else len(self.part_names) + (-1 - side)
        if int(self.geom_model.collisionPairs[p].first) != obj:
            a, b = b, a
        return a, b, float(r.min_distance)

    def pair_name(self, p: int) -> tuple[str, str]:
        """``(robot part, body)`` of pair ``p`` (``(moving body, fixed body)`` for such a pair)."""
        a, b = self.pairs[p]
        first = self.part_names[a] if a >= 0 else self.body_names[-1 - a]
        other = self.body_names[b] if b >= 0 else self.part_names[-1 - b]
        return first, other

    def pair_subject(self, p: int) -> str:
        """Pair ``p``'s first side as messages say it: ``the robot's torch``, ``'box' (moved by ...)``."""
        a = int(self.pairs[p, 0])
        if a >= 0:
            return f"the robot's {self.part_names[a]}"
        name = self.positioner.name if self.positioner is not None else ""
        return f"{self.body_names[-1 - a]!r} (moved by the positioner {name!r})"

    def swept_bounds(self, qd: np.ndarray, dt: float) -> np.ndarray:
        """``(K, P)`` bounds [m] of how much any point of a pair's parts moves within ``dt/2`` of each sample.

        ``qd`` ``(K, dof)``; the acceleration term uses the stacked limits (:attr:`limits`).
        """
        qd = np.abs(self.configurations(qd, "the collision check's velocities"))
        acc = np.asarray(self.limits.acceleration, dtype=float)
        return self.pair_bounds(qd * (dt / 2.0) + acc * dt * dt / 8.0)

    def pair_bounds(self, dtheta: np.ndarray) -> np.ndarray:
        """``(K, P)`` bounds [m] of how far a pair's parts move when the joints turn by ``dtheta``.

        ``dtheta`` ``(K, dof)`` [rad, or m for a prismatic axis] bounds each joint's (axis') turn;
        a pair adds both sides' bounds (a fixed body's is zero).
        """
        dtheta = np.atleast_2d(dtheta)
        per_part = dtheta @ self.levers.T  # (K, n_parts)
        per_body = dtheta @ self.body_levers.T  # (K, n_bodies)
        a = self.pairs[:, 0]
        b = self.pairs[:, 1]
        out = np.where(a >= 0, per_part[:, np.maximum(a, 0)], per_body[:, np.maximum(-1 - a, 0)])
        out += np.where(b >= 0, per_body[:, np.maximum(b, 0)], per_part[:, np.maximum(-1 - b, 0)])
        return out


@dataclass(frozen=True)
class Clearance:
    """The closest approach over a checked motion.

    Attributes:
        min_distance_m: The smallest distance over every pair and sample [m].
        robot_part: The robot part there (or, for a pair of a body the positioner moves and a
            fixed body, the moving body: :meth:`CollisionModel.pair_name`'s first name).
        body: The body (or robot part) there.
        sample: The sample index.
        min_proven_m: The smallest ``d - δ`` (distance less the motion bound) [m].
        n_samples: Samples checked.
        n_pairs: Pairs per sample.
    """

    min_distance_m: float
    robot_part: str
    body: str
    sample: int
    min_proven_m: float
    n_samples: int
    n_pairs: int


def _coal_shape(shape: LinkShape | Body | AxisShape) -> Any:
    """The coal geometry of a robot part or a body (their shape fields share names).

    A mesh gets its :func:`~weldopt.planning.cell.mesh_cull.placeholder` (its tree is built
    when first needed: :class:`~weldopt.planning.cell.mesh_cull.MeshCull`).
    """
    import coal

    if shape.kind == "capsule":
        return coal.Capsule(float(shape.radius), float(shape.length))
    if shape.kind == "box":
        assert shape.size is not None
        return coal.Box(*map(float, shape.size))
    if shape.kind == "cylinder":
        return coal.Cylinder(float(shape.radius), float(shape.length))
    if shape.kind == "sphere":
        return coal.Sphere(float(shape.radius))
    vertices, faces = getattr(shape, "vertices", None), getattr(shape, "faces", None)
    assert shape.kind == "mesh" and vertices is not None and faces is not None
    return placeholder(vertices)


def build_collision_model(robot: Robot, cell: Cell) -> CollisionModel:
    """The robot's parts and the cell's bodies as a Pinocchio geometry model, and the pairs checked.

    Args:
        robot: The robot (its tool decides the torch capsule).
        cell: The cell (margin, torch capsule, bodies in frame 0 or, ``on_positioner``, in the
            table frame, and the positioner).

    Returns:
        The model; see the module docstring for the parts and the pairs.

    Raises:
        InputError: A body is on the positioner but the cell has none.
    """
    import pinocchio as pin

    pos = cell.positioner
    check_cell_triangles({b.name: len(b.faces) for b in cell.bodies if b.faces is not None})
    fixed, carried = fixed_and_carried(cell.bodies)
    if carried and pos is None:
        raise InputError(
            f'body {carried[0].name!r} is on the positioner (frame = "positioner"), but the '
            "cell has no [positioner]"
        )
    parts = robot_parts(robot, cell.torch)
    dof = 6 if pos is None else 6 + pos.n
    pin_model, axis_ids = (robot.model, []) if pos is None else positioner_model(robot.model, pos)
    movers = [] if pos is None else moving_bodies(pos, carried)
    gm = pin.GeometryModel()
    pending: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # the meshes: trees when needed

    def add(name: str, joint: int, T: np.ndarray, shape: Any) -> None:
        T = np.asarray(T, dtype=float)
        se3 = pin.SE3(T[:3, :3].copy(), T[:3, 3].copy())
        g = gm.addGeometryObject(pin.GeometryObject(name, joint, se3, _coal_shape(shape)))
        if shape.kind == "mesh":
            pending[g] = (shape.vertices, shape.faces)

    for p in parts:
        add(p.name, p.joint, p.T_joint_shape, p)
    n = len(parts)
    for b in fixed:
        add(f"body:{b.name}", 0, b.T_0_body, b)
    for mv in movers:
        add(f"body:{mv.name}", axis_ids[mv.axis], mv.T_axis_shape, mv.shape)
    n_bodies = len(fixed) + len(movers)
    pairs = []
    for i in range(n):
        for j in range(n_bodies):
            gm.addCollisionPair(pin.CollisionPair(i, n + j))
            pairs.append((i, j))
    torch = n - 1
    for i, p in enumerate(parts[:-1]):
        if p.joint <= 2:
            gm.addCollisionPair(pin.CollisionPair(i, torch))
            pairs.append((torch, -1 - i))
    for i in range(len(movers)):  # a swinging part against every fixed body
        for j in range(len(fixed)):
            gm.addCollisionPair(pin.CollisionPair(n + j, n + len(fixed) + i))
            pairs.append((-1 - (len(fixed) + i), j))
    # levers L_pj: link lengths from o_j to o_i plus the part's reach from o_i
    link_len = np.array([np.linalg.norm(mdh_transform(r, 0.0)[:3, 3]) for r in robot.rows])
    levers = np.zeros((n, dof))
    for k, p in enumerate(parts):
        for j in range(1, p.joint + 1):  # joint j (1-based) moves parts on joints >= j
            levers[k, j - 1] = float(link_len[j : p.joint].sum()) + p.reach()
    body_levers = np.zeros((n_bodies, dof))
    if pos is not None:
        body_levers[len(fixed) :] = carried_levers(pos, movers, dof)
    solids, kinds = solid_pairs(
        len(parts),
        [*fixed, *(mv.shape for mv in movers)],
        [*(b.name for b in fixed), *(mv.name for mv in movers)],
        pairs,
    )
    meshed = add_proxies(gm, len(pairs), n, [*fixed, *(mv.shape for mv in movers)])
    cull = None
    if meshed:  # its data (both made anew when a mesh's tree is built)
        closed = {sp.body: sp.solid for sp in solids}
        cull = cull_data(gm, len(pairs), meshed, GJK_TOLERANCE, cell.margin, pending, closed)
        gd = cull.full
    else:
        gd = pin.GeometryData(gm)
        for request in gd.distanceRequests:  # coal's default (1e-6 m) is coarser than FD checks
            request.gjk_tolerance = GJK_TOLERANCE
    return CollisionModel(
        robot=robot,
        margin=float(cell.margin),
        part_names=tuple(p.name for p in parts),
        body_names=tuple(b.name for b in fixed) + tuple(mv.name for mv in movers),
        pairs=np.array(pairs, dtype=int).reshape(-1, 2),
        levers=levers,
        geom_model=gm,
        _geom_data=gd,
        data=pin_model.createData(),
        pin_model=pin_model,
        limits=stacked_limits(robot.limits, pos),
        body_levers=body_levers,
        dof=dof,
        positioner=pos,
        solids=solids,
        mesh_bodies=kinds,
        cull=cull,
    )


def check_motion(
    model: CollisionModel,
    q: np.ndarray,
    qd: np.ndarray | None = None,
    dt: float = 0.0,
    *,
    what: str = "the trajectory",
    describe: Any = None,
) -> Clearance:
    """Check every sample of a motion, and (with ``qd``, ``dt``) the motion between samples.

    Args:
        model: The collision model.
        q: ``(K, dof)`` configurations [rad]: the joints, then a positioner's axes (the
            stacked ``x``; 6 columns without one).
        qd: ``(K, dof)`` their velocities [rad/s], or ``None`` for isolated configurations.
        dt: Sampling period [s] (with ``qd``).
        what: What the samples are, for messages (``"seam 'upper'"``).
        describe: ``describe(k) -> str``: where sample ``k`` is (``"t = 1.234 s, weld"``).

    Returns:
        The closest approach.

    Raises:
        CollisionFound: A pair is closer than the margin at a sample, or cannot be proven
            clear of it between two samples; the message contains ``collision`` and names
            the samples, the robot part (or the moving body) and the body.
        InputError: ``q`` or ``qd`` does not have :attr:`CollisionModel.dof` columns (a
            positioner's axes left out), naming ``what``.
    """
    q = model.configurations(q, what)
    if qd is not None:
        qd = model.configurations(qd, f"{what} (its velocities)")
        if len(qd) != len(q):
            raise InputError(f"{what}: {len(q)} configurations but {len(qd)} velocities")
    if len(model.pairs) == 0:
        return Clearance(math.inf, "", "", 0, math.inf, len(q), 0)
    d = model.distances(q)
    delta = np.zeros_like(d) if qd is None else model.swept_bounds(qd, dt)
    proven = d - delta
    where = describe or (lambda k: f"sample {k}")
    k, p = np.unravel_index(int(np.argmin(d)), d.shape)
    part, body = model.pair_name(int(p))
    if d[k, p] < model.margin:
        kind = "collision" if d[k, p] <= 0.0 else "collision margin violated"
        gap = f"{d[k, p] * 1e3:.2f} mm from {body!r}"
        if d[k, p] < 0.0 and any(p in sp.pairs for sp in model.solids):
            depth = "deep" if body in model.mesh_hulls else "from its surface"
            gap = f"inside {body!r} (a closed mesh, a solid), {-d[k, p] * 1e3:.2f} mm {depth}"
        raise CollisionFound(
            f"{kind} in {what} at {where(int(k))}: {model.pair_subject(int(p))} is "
            f"{gap} (the margin is {model.margin * 1e3:.3g} mm)",
            sample=int(k),
        )
    min_proven = float(proven.min())
    if min_proven < model.margin:  # the first bound does not close: refine before refusing
        from weldopt.planning.cell.proof import refine, refusal

        assert qd is not None
        refined = refine(model, q, qd, dt, d)
        if refined.open is not None:
            o = refined.open
            raise CollisionFound(refusal(model, o, what, where), sample=o.interval)
        min_proven = refined.min_proven_m
    return Clearance(float(d[k, p]), part, body, int(k), min_proven, len(q), len(model.pairs))
