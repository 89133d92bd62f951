"""Path IK as a shortest path over the Panda's analytic IK solutions.

Every waypoint of a tcp path is solved in closed form for a grid of redundancy values ``q7``
and the four arm branches (:func:`reorient.planning.analytic_ik.solve_tcp`), all waypoints in
one call. Those solutions are the nodes of a layered graph, one layer per waypoint; an edge joins
two nodes of consecutive layers whose configurations differ by at most ``max_joint_jump`` in
every joint. Dynamic programming finds the path of least cost through the layers:

.. math::

    \\min_{k_0, \\dots, k_{n-1}} \\; \\sum_i c(q_{i, k_i}) + \\sum_i \\| W (q_{i+1, k_{i+1}} -
    q_{i, k_i}) \\|^2, \\qquad W = \\operatorname{diag}(1 / \\dot q_{max})

with a node cost :math:`c` that grows as a joint nears its limit, and edges weighted by the
joints' speed limits (the time a step costs the timing: a path of small, even steps in the
slowest joints is a fast one). A warm-started local solver follows one branch from one seed and
gives up at the first waypoint it cannot track; the shortest path finds a path whenever the grid
holds one, and when none exists it names the first waypoint that no path reaches, and why.

The grid leaves ``q7`` piecewise constant; the chosen ``q7`` sequence is then optimised
continuously on the same branches (:func:`_refined`, Gauss-Newton on the weighted squared steps),
kept where the path stays valid and its cost falls.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from reorient.planning.analytic_ik import q7_grid, solve_tcp, solve_tcp_paired, tcp_fk

#: Redundancy values of the grid, over joint 7's range.
Q7_VALUES = 36
#: Weight of the joint-limit proximity cost (per joint, 0 beyond ``LIMIT_SOFT_ZONE``).
LIMIT_COST = 1e-3
#: Distance from a joint limit within which the node cost grows [rad].
LIMIT_SOFT_ZONE = 0.3
#: Speed limits that weigh the steps (the Panda's datasheet velocity limits) [rad/s].
VELOCITY_WEIGHTS = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
#: Acceleration limits that weigh the second differences in the refinement [rad/s^2].
ACCELERATION_WEIGHTS = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])
#: The grid holds every how many waypoints of a path (the rest are filled in on the chosen
#: branches, :func:`_filled`).
GRID_STRIDE = 3
#: How far (in any entry of the pose matrix) ``q_start`` may put the tcp from the first pose.
START_TOLERANCE = 2e-3
#: Weight of the approach's travel to the path's first node against the path's own steps.
APPROACH_COST = 1.0
#: Gauss-Newton refinement of the grid path's q7 sequence (:func:`_refined`): iterations, the
#: finite-difference step [rad], the damping and the largest change per iteration [rad].
REFINE_ITERATIONS = 8
REFINE_DELTA = 1e-5
REFINE_DAMPING = 1e-6
REFINE_MAX_STEP = 0.3
#: How many times a refinement step is halved before the refinement stops.
REFINE_HALVINGS = 3


@dataclass(frozen=True, eq=False)
class GridPath:
    """The shortest path through a path's IK grid.

    Attributes:
        q: Configurations, shape (n, 7) [rad]; NaN rows from ``failure_index`` on.
        success: Whether a path through every waypoint exists.
        failure_index: First waypoint that no path reaches, None on success.
        reason: "" on success, else why, e.g. ``"ik: no solution within the joint limits at
            waypoint 12 of 60"``.
        cost: The path's cost (inf on failure).
    """

    q: np.ndarray
    success: bool
    failure_index: int | None
    reason: str
    cost: float


def limit_cost(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Node cost of configurations ``q`` (..., 7): ``LIMIT_COST`` times the sum over joints of
    ``(1 - d / LIMIT_SOFT_ZONE)^2`` for a joint ``d`` [rad] from its nearest limit within the zone,
    shape (...)."""
    d = np.minimum(q - lower, upper - q)
    return LIMIT_COST * (np.clip(1.0 - d / LIMIT_SOFT_ZONE, 0.0, None) ** 2).sum(axis=-1)


def path_nodes(
    X_WG_path: np.ndarray,
    q7: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    limit_margin: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Every analytic IK solution of every waypoint: configurations (n, m * 4, 7) [rad] and their
    validity (n, m * 4) for the ``m`` values ``q7``."""
    sol = solve_tcp(X_WG_path, q7, lower, upper, limit_margin)
    n = len(X_WG_path)
    return sol.q.reshape(n, -1, 7), sol.valid.reshape(n, -1)


def shortest_path(
    Q: np.ndarray,
    valid: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    max_joint_jump: float,
    q_start: np.ndarray | None = None,
    q_ref: np.ndarray | None = None,
) -> GridPath:
    """Dynamic programming over the layered graph of ``Q`` (n, N, 7) with ``valid`` (n, N).

    Args:
        Q: Candidate configurations per waypoint [rad].
        valid: Which candidates are solutions within the limits (and collision-free where
            checked).
        lower: Joint lower limits, shape (7,) [rad].
        upper: Joint upper limits, shape (7,) [rad].
        max_joint_jump: Largest change of any joint between consecutive waypoints [rad].
        q_start: If given, the path starts exactly here (the first layer is replaced by it).
        q_ref: If given, where the arm is before the path (7,) [rad]: the first node costs
            ``APPROACH_COST`` times its weighted squared distance from there (the approach's
            travel, which the arm makes at full speed, while the pivot's is paced by the object).

    Returns:
        The cheapest path, or the first waypoint no path reaches with the reason.
    """
    n = len(Q)
    if q_start is not None:
        Q, valid = Q.copy(), valid.copy()
        Q[0, 0], valid[0] = q_start, False
        valid[0, 0] = True
    counts = valid.sum(axis=1)
    if n == 0:
        return _failed(0, 0, "ik: empty path")
    if not counts.all():  # a waypoint without a solution: no path reaches it
        k = int(np.argmin(counts > 0))
        return _failed(n, k, f"ik: no solution within the joint limits at waypoint {k} of {n}")
    w = (1.0 / VELOCITY_WEIGHTS)[:, None, None]
    nodes = np.full(valid.shape, np.inf)
    nodes[valid] = limit_cost(Q[valid], lower, upper)
    if q_ref is not None and q_start is None:
        nodes[0] += APPROACH_COST * ((Q[0] - q_ref) ** 2 @ VELOCITY_WEIGHTS**-2)
    layers = [np.flatnonzero(v) for v in valid]
    QT = np.moveaxis(Q, -1, 1)  # joint-first (n, 7, N): the reductions run over 7 slabs
    a = QT[0][:, layers[0]]
    cost = nodes[0, layers[0]]
    back = []
    for i in range(1, n):
        b = QT[i][:, layers[i]]
        step = np.abs(b[:, None, :] - a[:, :, None])  # (7, from, to)
        total = ((w * step) ** 2).sum(axis=0)
        total[step.max(axis=0) > max_joint_jump] = np.inf
        total += cost[:, None]
        k = total.argmin(axis=0)
        cost = total[k, np.arange(b.shape[1])] + nodes[i, layers[i]]
        back.append(k)
        if not np.isfinite(cost).any():
            reason = (
                f"ik: no (q7, branch) node at waypoint {i} of {n} connects to waypoint {i - 1} "
                f"within {max_joint_jump:.2f} rad per joint"
            )
            return _failed(n, i, reason)
        a = b
    j = int(np.argmin(cost))
    best = float(cost[j])
    q = np.empty((n, 7))
    for i in range(n - 1, -1, -1):
        q[i] = Q[i, layers[i][j]]
        if i:
            j = int(back[i - 1][j])
    return GridPath(q, True, None, "", best)


def _failed(n: int, index: int, reason: str) -> GridPath:
    return GridPath(np.full((n, 7), np.nan), False, index, reason, float("inf"))


def path_cost(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """The cost of a joint path ``q`` (n, 7) [rad] as :func:`shortest_path` counts it (without
    the travel to its first node): weighted squared steps plus the limit proximity."""
    steps = float((np.diff(q, axis=0) ** 2 @ VELOCITY_WEIGHTS**-2).sum())
    return steps + float(limit_cost(q, lower, upper).sum())


def _on_branch(
    X: np.ndarray, q7: np.ndarray, near: np.ndarray, lower: np.ndarray, upper: np.ndarray,
    margin: float,
) -> np.ndarray | None:  # fmt: skip
    """The solutions at ``X`` (n, 4, 4) with joint 7 at ``q7`` (n,) nearest ``near`` (n, 7),
    or None where one waypoint has no valid solution."""
    sol = solve_tcp_paired(X, q7, lower, upper, margin)
    d = np.abs(sol.q[:, 0] - near[:, None, :]).max(axis=-1)
    d[~sol.valid[:, 0]] = np.inf
    k = np.argmin(d, axis=1)
    if not np.isfinite(d[np.arange(len(X)), k]).all():
        return None
    return sol.q[np.arange(len(X)), 0, k]


@functools.lru_cache(maxsize=16)
def _smoothness_forms(n: int) -> np.ndarray:
    """Per joint, the quadratic form ``G_j`` (7, n, n) with ``q_j^T G_j q_j`` the sum of the
    squared velocities and accelerations of joint ``j`` over a unit-duration path of ``n``
    waypoints, each over its limit (first and second differences over ``h = 1 / (n - 1)``)."""
    h = 1.0 / (n - 1)
    first = (np.eye(n, k=1) - np.eye(n))[:-1] / h
    second = (np.eye(n, k=1) - 2.0 * np.eye(n) + np.eye(n, k=-1))[1:-1] / h**2
    G = (first.T @ first)[None] / VELOCITY_WEIGHTS[:, None, None] ** 2
    G = G + (second.T @ second)[None] / ACCELERATION_WEIGHTS[:, None, None] ** 2
    G.flags.writeable = False
    return G


def smoothness(q: np.ndarray) -> float:
    """What the timing of a joint path ``q`` (n, 7) [rad] pays for: the sum of its squared joint
    velocities and accelerations over a unit duration, each over its joint's limit."""
    G = _smoothness_forms(len(q))
    return float(np.einsum("kj,jkl,lj->", q, G, q))


def _refined(
    q: np.ndarray,
    X_WG_path: np.ndarray,
    bounds: tuple[np.ndarray, np.ndarray, float],
    max_joint_jump: float,
    fixed_start: bool,
) -> GridPath:
    r"""The grid path with its ``q7`` sequence optimised continuously (Gauss-Newton).

    The grid leaves ``q7`` piecewise constant, and where the grid path changes ``q7`` it does so
    by a whole grid step between two waypoints, which the timing pays for: the duration of a
    path is set by its joints' peak velocity and acceleration. With each waypoint kept on its
    branch, the configuration is a function of ``q7`` alone, :math:`q_k(q_{7,k})`; linearised,
    :math:`q_k + J_k \Delta_k` with :math:`J_k = \partial q_k / \partial q_{7,k}` (a finite
    difference of the closed form), the squared velocities and accelerations over their limits
    (:func:`smoothness`), :math:`\sum_j (q_j + J_j \Delta)^T G_j (q_j + J_j \Delta)` with
    :math:`G_j` the forms of the first and second differences, are a linear least-squares
    problem in :math:`\Delta`. A few damped
    steps, each kept only if the path stays valid (limits, jumps) and smoother.
    """
    lower, upper, limit_margin = bounds
    n = len(q)
    if n < 4:
        return GridPath(q, True, None, "", path_cost(q, lower, upper))
    G = _smoothness_forms(n)
    cost = smoothness(q)
    for _ in range(REFINE_ITERATIONS):
        q7 = q[:, 6]
        qd = _on_branch(X_WG_path, q7 + REFINE_DELTA, q, lower, upper, limit_margin)
        if qd is None:
            break
        J = (qd - q) / REFINE_DELTA  # (n, 7)
        # With q_j + J_j * Delta: H = sum_j (J_j J_j^T) * G_j, g = sum_j J_j * (G_j q_j).
        H = np.einsum("kj,jkl,lj->kl", J, G, J) + REFINE_DAMPING * np.eye(n)
        g = np.einsum("kj,jkl,lj->k", J, G, q)
        if fixed_start:  # Delta_0 = 0
            H[0], H[:, 0], g[0] = 0.0, 0.0, 0.0
            H[0, 0] = 1.0
        delta = np.clip(np.linalg.solve(H, -g), -REFINE_MAX_STEP, REFINE_MAX_STEP)
        step = _line_search(X_WG_path, q, q7, delta, cost, bounds, max_joint_jump, fixed_start)
        if step is None:
            break
        q, cost = step
    return GridPath(q, True, None, "", path_cost(q, lower, upper))


def _line_search(
    X: np.ndarray,
    q: np.ndarray,
    q7: np.ndarray,
    delta: np.ndarray,
    cost: float,
    bounds: tuple[np.ndarray, np.ndarray, float],
    max_joint_jump: float,
    fixed_start: bool,
) -> tuple[np.ndarray, float] | None:
    """The first of the steps ``delta``, ``delta / 2``, ... (``REFINE_HALVINGS`` halvings) that
    keeps the path valid and lowers its cost: the new path and cost, else None."""
    lower, upper, margin = bounds
    for k in range(REFINE_HALVINGS + 1):
        q7_new = np.clip(q7 + 0.5**k * delta, lower[6] + margin, upper[6] - margin)
        q_new = _on_branch(X, q7_new, q, lower, upper, margin)
        if q_new is None:
            continue
        if fixed_start:
            q_new[0] = q[0]
        if np.abs(np.diff(q_new, axis=0)).max() > max_joint_jump:
            continue
        new_cost = smoothness(q_new)
        if new_cost < cost:
            return q_new, new_cost
    return None


def solve_path_grid(
    X_WG_path: npt.ArrayLike,
    lower: np.ndarray,
    upper: np.ndarray,
    limit_margin: float,
    max_joint_jump: float,
    q_start: npt.ArrayLike | None = None,
    q_ref: npt.ArrayLike | None = None,
    q7: npt.ArrayLike | None = None,
    refine: bool = True,
) -> GridPath:
    """The cheapest joint path through the tcp poses ``X_WG_path`` (n, 4, 4) over the
    ``(waypoint, q7, branch)`` grid, smoothed.

    Args:
        X_WG_path: Tcp poses in world, shape (n, 4, 4).
        lower: Joint lower limits, shape (7,) [rad].
        upper: Joint upper limits, shape (7,) [rad].
        limit_margin: Nodes closer than this to a joint limit are not solutions [rad].
        max_joint_jump: Largest change of a joint between consecutive waypoints [rad].
        q_start: If given, the path starts at this configuration (which must put the tcp at
            the first pose: e.g. the end of the previous segment), shape (7,) [rad].
        q_ref: Where the arm is before the path (its travel to the first node is a cost),
            shape (7,) [rad]; ignored with ``q_start``.
        q7: The redundancy grid [rad]; ``Q7_VALUES`` values over joint 7's range by default.
        refine: Optimise the grid path's ``q7`` sequence continuously (:func:`_refined`); without
            it the path is the grid's, filled in between its waypoints.

    Returns:
        The path (configurations, or the first waypoint no path reaches and why).
    """
    Xs = np.asarray(X_WG_path, dtype=float)
    if Xs.ndim != 3 or Xs.shape[1:] != (4, 4) or len(Xs) == 0:
        raise ValueError(f"Expected X_WG_path of shape (n, 4, 4), got {Xs.shape}")
    grid = q7_grid(Q7_VALUES, lower, upper, limit_margin) if q7 is None else np.asarray(q7)
    start = None if q_start is None else np.asarray(q_start, dtype=float)
    if start is not None:
        # Within the local solver's tolerances (0.1 mm, 1 mrad): a path may start where it ended.
        if np.abs(tcp_fk(start) - Xs[0]).max() > START_TOLERANCE:
            raise ValueError("q_start does not put the tcp at the first pose of X_WG_path")
        grid = np.unique(np.r_[grid, start[6]])  # the path may keep the start's q7
    ref = None if q_ref is None else np.asarray(q_ref, dtype=float)
    bounds = (lower, upper, limit_margin)
    n = len(Xs)
    if GRID_STRIDE > 1 and n > 2 * GRID_STRIDE:
        idx = np.unique(np.r_[np.arange(0, n, GRID_STRIDE), n - 1])
        jump = GRID_STRIDE * max_joint_jump  # a fine path's nodes here differ by at most this
    else:
        idx, jump = np.arange(n), max_joint_jump
    Q, valid = path_nodes(Xs[idx], grid, lower, upper, limit_margin)
    coarse = shortest_path(Q, valid, lower, upper, jump, start, ref)
    if not coarse.success:  # no fine path either (a coarse failure is one on the fine grid)
        return _on_full_path(coarse, idx, Xs, grid, bounds)
    q = _filled(Xs, idx, coarse.q, bounds, max_joint_jump, start)
    if q is not None:
        if refine:
            return _refined(q, Xs, bounds, max_joint_jump, start is not None)
        return GridPath(q, True, None, "", path_cost(q, lower, upper))
    # The fill failed: every waypoint in the grid.
    Q, valid = path_nodes(Xs, grid, lower, upper, limit_margin)
    path = shortest_path(Q, valid, lower, upper, max_joint_jump, start, ref)
    if not path.success or not refine:
        return path
    return _refined(path.q, Xs, bounds, max_joint_jump, start is not None)


def _on_full_path(
    coarse: GridPath,
    idx: np.ndarray,
    Xs: np.ndarray,
    grid: np.ndarray,
    bounds: tuple[np.ndarray, np.ndarray, float],
) -> GridPath:
    """A failure of the grid over the waypoints ``idx`` of the path ``Xs`` named on the full
    path: a waypoint without a solution is the first such waypoint of the full path (those
    between ``idx`` are solved to find it)."""
    assert coarse.failure_index is not None
    n, k = len(Xs), coarse.failure_index
    if "no solution" in coarse.reason:
        lo = int(idx[k - 1]) + 1 if k > 0 else 0
        _, valid = path_nodes(Xs[lo : idx[k] + 1], grid, *bounds)
        first = lo + int(np.argmin(valid.any(axis=1)))
        return _failed(
            n, first, f"ik: no solution within the joint limits at waypoint {first} of {n}"
        )
    reason = coarse.reason.replace(f"waypoint {k} of {len(idx)}", f"waypoint {idx[k]} of {n}")
    reason = reason.replace(f"waypoint {k - 1} ", f"waypoint {idx[k - 1]} ")
    return _failed(n, int(idx[k]), reason)


def _filled(
    Xs: np.ndarray,
    idx: np.ndarray,
    q_coarse: np.ndarray,
    bounds: tuple[np.ndarray, np.ndarray, float],
    max_joint_jump: float,
    start: np.ndarray | None,
) -> np.ndarray | None:
    """A path through the grid's waypoints ``idx`` with the waypoints between filled in on the
    same branches at ``q7`` interpolated linearly, (n, 7); None if that leaves the limits or
    jumps."""
    lower, upper, margin = bounds
    n = len(Xs)
    if len(idx) == n:
        return q_coarse
    near = np.stack([np.interp(np.arange(n), idx, q_coarse[:, j]) for j in range(7)], axis=1)
    q = _on_branch(Xs, near[:, 6], near, lower, upper, margin)
    if q is None:
        return None
    if start is not None:
        q[0] = start
    if np.abs(np.diff(q, axis=0)).max() > max_joint_jump:
        return None
    return q
