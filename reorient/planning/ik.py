"""Inverse kinematics of the ``tcp`` site with mink, for single poses and dense Cartesian paths.

The IK runs on a model of the robot alone (``reorient.sim.scene.panda_spec()`` compiled without
objects), so the configuration holds the 7 arm joints and the 2 finger joints only. The fingers
are held open and frozen with a ``mink.DofFreezingTask`` passed as an equality constraint: the arm
then solves exactly the problem it would solve with the fingers deleted.

Each iteration solves the differential IK quadratic program

.. math::

    \\min_{\\Delta q} \\; \\| J_G \\Delta q + e_G \\|^2 + w_p^2 \\| \\Delta q - (q_s - q) \\|^2
    \\quad \\text{s.t.} \\quad q_{min} \\le q + \\Delta q \\le q_{max}

(a ``FrameTask`` on the tcp with error :math:`e_G`, a small ``PostureTask`` toward the seed
:math:`q_s`, ``ConfigurationLimit``) with daqp and takes the full step (``dt = 1``): the program
``mink.solve_ik`` builds, assembled for this one problem by
:class:`reorient.planning.diffik.DiffIKStep` (the same steps bit for bit, each in a third of the
time).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from dataclasses import dataclass

import mink
import mujoco
import numpy as np
import numpy.typing as npt

from reorient.planning import diffik
from reorient.planning.analytic_ik import q7_grid, solve_tcp, tcp_fk
from reorient.planning.path_ik import Q7_VALUES, solve_path_grid
from reorient.sim.panda import ARM_JOINTS, FINGER_OPEN, HOME_Q, arm_joint_limits, panda_spec

#: Largest distance from the shoulder (joint 2 axis, 0.333 m above the base) to the tcp [m]: the
#: largest reach over random configurations, plus a margin (see docs/history.md, Reach limit).
MAX_REACH = 0.96
SHOULDER_W = np.array([0.0, 0.0, 0.333])
#: How a pivot's path is searched (:class:`PandaIK`'s ``path_search``).
PATH_SEARCHES = ("local", "grid")
#: The default path search: the batched grid search (``local`` is the planner of the studies
#: before it, kept as the reference it is measured against; see docs/history.md, Batched
#: planning).
DEFAULT_PATH_SEARCH = "grid"


@dataclass(frozen=True, eq=False)
class IKResult:
    """Result of one IK solve.

    Attributes:
        q: Arm configuration, shape (7,) [rad]; the last iterate when ``success`` is False.
        success: Whether both tolerances were met.
        position_error: Distance between the tcp and its target [m].
        rotation_error: Angle of the rotation between the tcp and its target [rad].
        iterations: Number of QP iterations taken.
    """

    q: np.ndarray
    success: bool
    position_error: float
    rotation_error: float
    iterations: int


@dataclass(frozen=True, eq=False)
class PathIKResult:
    """Result of IK along a path of tcp poses; rows from ``failure_index + 1`` on are NaN.

    Attributes:
        q: Arm configurations, shape (n, 7) [rad].
        position_error: Per waypoint, shape (n,) [m].
        rotation_error: Per waypoint, shape (n,) [rad].
        manipulability: Yoshikawa index :math:`\\sqrt{\\det(J J^T)}` of the 6x7 tcp Jacobian,
            shape (n,).
        success: Whether every waypoint converged within the limits and without a jump.
        failure_index: First failing waypoint, None on success.
        reason: "" on success, else why, e.g. ``"ik: waypoint 12 residual 3.1 mm"``.
    """

    q: np.ndarray
    position_error: np.ndarray
    rotation_error: np.ndarray
    manipulability: np.ndarray
    success: bool
    failure_index: int | None
    reason: str


def _pose(X: npt.ArrayLike, name: str) -> np.ndarray:
    X = np.asarray(X, dtype=float)
    if X.shape != (4, 4) or not np.all(np.isfinite(X)):
        raise ValueError(f"Expected {name} as a finite (4, 4) pose, got shape {X.shape}")
    return X


def _rotation_angle(R: np.ndarray) -> float:
    c = 0.5 * (np.trace(R) - 1.0)
    # np.clip(c, -1, 1) of a scalar without its dispatch, which is costly in this inner loop (see
    # docs/history.md, IK inner loop); a NaN stays NaN as with np.clip (min and max return their
    # first argument when it is NaN).
    return float(np.arccos(min(max(c, -1.0), 1.0)))


class PandaIK:
    """Damped, joint-limited IK of the Panda's ``tcp`` site (mink + daqp).

    Args:
        pos_tol: Position tolerance [m].
        rot_tol: Rotation tolerance [rad].
        max_iters: Iteration cap per solve.
        posture_cost: Cost of the posture task toward the seed [1/rad]; small, so that it only
            picks the solution in the arm's null space.
        lm_damping: Levenberg-Marquardt damping of the frame task (large steps when far away).
        stall_iters: Give up when the error has not halved within this many iterations.
        limit_margin: A path waypoint closer than this to a joint limit fails [rad].
        max_joint_jump: A path fails when consecutive waypoints differ by more in a joint [rad].
        path_search: How the pivot planner (:func:`reorient.planning.pivot.plan_pivot`) solves a
            grasp's path, one of :data:`PATH_SEARCHES`: ``"local"``, this solver warm-started
            from a few seeds at the grasp (and the other arm branches there, rigid), the
            planner before the grid search; ``"grid"`` (the default), the batched search: every
            edge's grasps screened in closed form (36 q7 values, 8 branches) in one call, the
            local search over those that pass, and for an object that no grasp plans locally a
            second pass: feasibility and the grasp configuration from the shortest path over the
            analytic IK grid (:meth:`solve_path_grid`), this solver following from there.
        mink_step: Iterate ``mink.solve_ik`` itself rather than
            :class:`reorient.planning.diffik.DiffIKStep`, which takes the same steps bit for bit
            in a third of the time (the reference it is tested against).
    """

    def __init__(
        self,
        pos_tol: float = 1e-4,
        rot_tol: float = 1e-3,
        max_iters: int = 60,
        posture_cost: float = 1e-3,
        lm_damping: float = 0.1,
        stall_iters: int = 10,
        limit_margin: float = 0.01,
        max_joint_jump: float = 0.3,
        path_search: str = DEFAULT_PATH_SEARCH,
        mink_step: bool = False,
    ) -> None:
        if pos_tol <= 0 or rot_tol <= 0 or max_iters < 1:
            raise ValueError("pos_tol and rot_tol must be positive and max_iters at least 1")
        if path_search not in PATH_SEARCHES:
            raise ValueError(f"Unknown path_search {path_search!r}; valid: {PATH_SEARCHES}")
        self.path_search = path_search
        self.pos_tol, self.rot_tol, self.max_iters = pos_tol, rot_tol, max_iters
        self.stall_iters, self.limit_margin = stall_iters, limit_margin
        self.max_joint_jump = max_joint_jump
        self.model = panda_spec().compile()
        m = self.model
        self._qadr = np.array([m.joint(n).qposadr[0] for n in ARM_JOINTS])
        self._dadr = np.array([m.joint(n).dofadr[0] for n in ARM_JOINTS])
        fingers = [j for j in range(m.njnt) if m.joint(j).name not in ARM_JOINTS]
        self.lower, self.upper = arm_joint_limits(m)
        self._q0 = m.qpos0.copy()
        self._q0[m.jnt_qposadr[fingers]] = FINGER_OPEN
        self._site = m.site("tcp").id
        self.configuration = mink.Configuration(m, self._q0)
        self.frame_task = mink.FrameTask(
            "tcp", "site", position_cost=1.0, orientation_cost=1.0, lm_damping=lm_damping
        )
        self.posture_task = mink.PostureTask(m, cost=posture_cost)
        self.limits = [mink.ConfigurationLimit(m)]
        self.constraints = [mink.DofFreezingTask(m, dof_indices=list(m.jnt_dofadr[fingers]))]
        self._data = mujoco.MjData(m)
        self._jac = np.zeros((6, m.nv))
        #: The step of each iteration: mink's, assembled for this problem (the same numbers in
        #: a third of the time, :mod:`reorient.planning.diffik`), or None for ``mink.solve_ik``.
        self._target, self._posture = np.zeros(7), self._q0
        self._step = (
            None
            if mink_step or not diffik.AVAILABLE
            else diffik.DiffIKStep(
                m,
                self.frame_task,
                self.posture_task,
                self.limits[0],
                self.constraints[0],
                self._site,
                self.configuration,
            )
        )

    def _full_q(self, q: npt.ArrayLike) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (7,) or not np.isfinite(q).all():
            raise ValueError(f"Expected 7 finite arm joint positions, got shape {q.shape}")
        full = self._q0.copy()
        full[self._qadr] = q.clip(self.lower, self.upper)  # np.clip, without its dispatch
        return full

    def _errors(self, X_WG: np.ndarray, d: mujoco.MjData) -> tuple[float, float]:
        """The tcp's distance and rotation angle from ``X_WG`` at the kinematics of ``d``."""
        diff = d.site_xpos[self._site] - X_WG[:3, 3]
        p_err = math.sqrt(diff.dot(diff))  # np.linalg.norm of a vector is sqrt(x . x)
        R = d.site_xmat[self._site].reshape(3, 3)
        return p_err, _rotation_angle(X_WG[:3, :3].T @ R)

    def solve(self, X_WG: npt.ArrayLike, q_seed: npt.ArrayLike) -> IKResult:
        """Solve for an arm configuration putting the tcp at ``X_WG``, warm-started at ``q_seed``.

        Targets farther than ``MAX_REACH`` from the shoulder are rejected without iterating, and
        iteration stops once the error stalls (unreachable targets are the expensive ones).

        Args:
            X_WG: Target tcp pose in world, shape (4, 4).
            q_seed: Initial guess and posture target, shape (7,) [rad].

        Returns:
            The result; ``success`` False (never an exception) when no solution was found.
        """
        return self._solve(_pose(X_WG, "X_WG"), q_seed)

    def _solve(self, X_WG: np.ndarray, q_seed: npt.ArrayLike) -> IKResult:
        """:meth:`solve` of a pose already checked to be a finite (4, 4) array."""
        q_full = self._full_q(q_seed)
        d = self._start(q_full, X_WG)
        p_err, r_err = self._errors(X_WG, d)
        if np.linalg.norm(X_WG[:3, 3] - SHOULDER_W) > MAX_REACH:
            return IKResult(q_full[self._qadr], False, p_err, r_err, 0)
        best, best_it, it = np.inf, 0, 0
        for it in range(1, self.max_iters + 1):
            self._advance()
            p_err, r_err = self._errors(X_WG, d)
            if p_err <= self.pos_tol and r_err <= self.rot_tol:
                return IKResult(d.qpos[self._qadr].copy(), True, p_err, r_err, it)
            err = p_err + 0.1 * r_err  # 0.1 m/rad: a hand-sized lever arm
            if err < 0.5 * best:
                best, best_it = err, it
            elif it - best_it >= self.stall_iters:
                break
        return IKResult(d.qpos[self._qadr].copy(), False, p_err, r_err, it)

    def _start(self, q_full: np.ndarray, X_WG: np.ndarray) -> mujoco.MjData:
        """Put the solver at ``q_full`` (nq,), toward the tcp pose ``X_WG`` with ``q_full`` as
        the posture target; the data it iterates in, its kinematics computed."""
        if self._step is None:  # mink itself
            self.configuration.update(q_full)
            self.posture_task.set_target(q_full)
            self.frame_task.set_target(mink.SE3.from_matrix(X_WG))
            return self.configuration.data
        self._target = mink.SE3.from_matrix(X_WG).wxyz_xyz
        self._posture = q_full
        self._step.kinematics(q_full)
        return self._step.data

    def _advance(self) -> None:
        """One step from the solver's configuration (:meth:`_start`), its kinematics computed."""
        if self._step is None:
            v = mink.solve_ik(
                self.configuration,
                [self.frame_task, self.posture_task],
                dt=1.0,
                solver="daqp",
                limits=self.limits,
                constraints=self.constraints,
            )
            self.configuration.integrate_inplace(v, 1.0)
        else:
            self._step.kinematics(self._step.step(self._target, self._posture))

    def solve_with_seeds(self, X_WG: npt.ArrayLike, seeds: list[np.ndarray]) -> IKResult:
        """Try ``seeds`` in order; return the first success that keeps ``limit_margin`` from
        every joint limit (the margin :meth:`solve_path` demands of each waypoint), else the first
        success, else the one with least error.

        A start within the margin is a certain failure of the path that begins there, and a seed
        can converge to one where another seed finds a solution far from every limit (see
        docs/history.md, Seeds clear of joint limits). The first of :meth:`solve_branches`,
        which solves no seed beyond it.
        """
        return next(self.solve_branches(X_WG, seeds))

    def solve_branches(self, X_WG: npt.ArrayLike, seeds: list[np.ndarray]) -> Iterator[IKResult]:
        """Solutions for ``X_WG`` from ``seeds``, one per arm branch, solved lazily: each success
        clear of the joint limits that differs from those before it by more than
        ``max_joint_jump`` in some joint, in seed order (the first is what
        :meth:`solve_with_seeds` returns). When no seed gives one, a single result: the first
        success, else the one with least error (``success`` False).

        A path that fails from one branch (a joint limit or the workspace's edge on the way) can
        succeed from another: the 7-joint arm reaches the same grasp with its elbow elsewhere.
        """
        if not seeds:
            raise ValueError("Expected at least one seed")
        found: list[IKResult] = []
        results = []
        for seed in seeds:
            res = self.solve(X_WG, seed)
            results.append(res)
            if not (res.success and self.clear_of_limits(res.q)):
                continue
            if all(np.abs(res.q - o.q).max() > self.max_joint_jump for o in found):
                found.append(res)
                yield res
        if not found:
            good = [r for r in results if r.success]
            yield (
                good[0]
                if good
                else min(results, key=lambda r: r.position_error + 0.1 * r.rotation_error)
            )

    def clear_of_limits(self, q: npt.ArrayLike) -> bool:
        """Whether every joint of ``q`` (7,) [rad] is at least ``limit_margin`` from its limits."""
        q = np.asarray(q, dtype=float)
        return bool(np.all(np.minimum(q - self.lower, self.upper - q) >= self.limit_margin))

    def solve_path(
        self, X_WG_path: npt.ArrayLike, q_seed: npt.ArrayLike, manipulability: bool = True
    ) -> PathIKResult:
        """Solve a dense path of tcp poses, each waypoint warm-started at the previous solution.

        Fails (without raising) at the first waypoint that does not converge, that lies within
        ``limit_margin`` of a joint limit, or (from waypoint 1 on) that differs from the
        previous one by more than ``max_joint_jump`` in a joint (a branch flip).

        Args:
            X_WG_path: Tcp poses in world, shape (n, 4, 4).
            q_seed: Seed for the first waypoint, shape (7,) [rad].
            manipulability: Whether to compute the manipulability (left NaN if not; it does not
                change the solution, and :meth:`path_manipulability` gives it afterwards).

        Returns:
            Per-waypoint configurations, errors and manipulability, with the failure reason.
        """
        Xs = np.asarray(X_WG_path, dtype=float)
        if Xs.ndim != 3 or Xs.shape[1:] != (4, 4) or len(Xs) == 0:
            raise ValueError(f"Expected X_WG_path of shape (n, 4, 4), got {Xs.shape}")
        if not np.isfinite(Xs).all():  # checked for all waypoints at once, not in each solve
            k = int(np.argmin(np.isfinite(Xs).all(axis=(1, 2))))
            raise ValueError(f"Expected finite poses in X_WG_path, waypoint {k} is not")
        n = len(Xs)
        q = np.full((n, 7), np.nan)
        pe, re, mu = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
        q_prev = np.asarray(q_seed, dtype=float)
        for i, X in enumerate(Xs):
            res = self._solve(X, q_prev)
            q[i], pe[i], re[i] = res.q, res.position_error, res.rotation_error
            if manipulability:
                mu[i] = self.manipulability(res.q)
            elif not np.isfinite(res.q).all():  # what manipulability would have raised
                raise ValueError(f"Expected 7 finite arm joint positions, got shape {res.q.shape}")
            reason = ""
            near = np.minimum(res.q - self.lower, self.upper - res.q) < self.limit_margin
            jump = np.abs(res.q - q_prev)
            if not res.success:
                reason = (
                    f"ik: waypoint {i} residual {1e3 * res.position_error:.1f} mm, "
                    f"{np.degrees(res.rotation_error):.2f} deg"
                )
            elif near.any():
                j = int(np.argmax(near))
                reason = f"ik: joint limit at waypoint {i} (joint{j + 1} = {res.q[j]:.3f} rad)"
            elif i > 0 and jump.max() > self.max_joint_jump:
                j = int(np.argmax(jump))
                reason = f"ik: joint jump at waypoint {i} (joint{j + 1} moved {jump[j]:.2f} rad)"
            if reason:
                return PathIKResult(q, pe, re, mu, False, i, reason)
            q_prev = res.q
        return PathIKResult(q, pe, re, mu, True, None, "")

    def solve_path_grid(
        self,
        X_WG_path: npt.ArrayLike,
        q_start: npt.ArrayLike | None = None,
        q_ref: npt.ArrayLike | None = None,
        refine: bool = True,
    ) -> PathIKResult:
        """Solve a path of tcp poses globally: the shortest path over every waypoint's analytic
        IK solutions (a grid of ``q7`` values, the eight arm branches), with this solver's
        ``limit_margin`` and ``max_joint_jump`` (:func:`reorient.planning.path_ik.solve_path_grid`).

        Unlike :meth:`solve_path`, which follows one branch from one seed and gives up where it
        cannot track the path, it finds a path whenever the grid holds one, and otherwise names
        the first waypoint that no path reaches. The residuals are those of the closed form
        (about 1e-15 m); ``manipulability`` is left NaN (:meth:`path_manipulability`).

        Args:
            X_WG_path: Tcp poses in world, shape (n, 4, 4).
            q_start: If given, the path starts at this configuration, shape (7,) [rad].
            q_ref: Where the arm is before the path (its travel there is a cost), (7,) [rad].
            refine: Smooth the grid's path (:func:`reorient.planning.path_ik.solve_path_grid`).
        """
        Xs = np.asarray(X_WG_path, dtype=float)
        path = solve_path_grid(
            Xs,
            self.lower,
            self.upper,
            self.limit_margin,
            self.max_joint_jump,
            q_start,
            q_ref,
            refine=refine,
        )
        n = len(Xs)
        pe, re = np.full(n, np.nan), np.full(n, np.nan)
        if path.success:
            X = tcp_fk(path.q)
            pe = np.linalg.norm(X[:, :3, 3] - Xs[:, :3, 3], axis=1)
            R = np.einsum("nji,njk->nik", Xs[:, :3, :3], X[:, :3, :3])
            re = np.arccos(np.clip(0.5 * (np.trace(R, axis1=1, axis2=2) - 1.0), -1.0, 1.0))
        return PathIKResult(
            path.q, pe, re, np.full(n, np.nan), path.success, path.failure_index, path.reason
        )

    def reachable(self, X_WG: npt.ArrayLike) -> np.ndarray:
        """Whether each tcp pose of ``X_WG`` (n, 4, 4) has an analytic IK solution clear of the
        joint limits by ``limit_margin`` for some ``q7`` of the grid and some branch, shape (n,)."""
        return self.reach_nodes(X_WG) > 0

    def reach_nodes(self, X_WG: npt.ArrayLike) -> np.ndarray:
        """How many (``q7`` of the grid, branch) analytic IK solutions of each tcp pose of
        ``X_WG`` (n, 4, 4) are clear of the joint limits by ``limit_margin``, shape (n,): 0 where
        it is out of reach, more the deeper inside the arm's workspace."""
        Xs = np.asarray(X_WG, dtype=float).reshape(-1, 4, 4)
        grid = q7_grid(Q7_VALUES, self.lower, self.upper, self.limit_margin)
        sol = solve_tcp(Xs, grid, self.lower, self.upper, self.limit_margin)
        return np.asarray(sol.valid.reshape(len(Xs), -1).sum(axis=1))

    def _kinematics(self, q: npt.ArrayLike) -> mujoco.MjData:
        d = self._data
        d.qpos[:] = self._full_q(q)
        mujoco.mj_kinematics(self.model, d)
        return d

    def fk(self, q: npt.ArrayLike) -> np.ndarray:
        """Tcp pose ``X_WG`` at arm configuration ``q`` (7,) [rad], shape (4, 4)."""
        d = self._kinematics(q)
        X = np.eye(4)
        X[:3, :3] = d.site_xmat[self._site].reshape(3, 3)
        X[:3, 3] = d.site_xpos[self._site]
        return X

    def path_manipulability(self, path: PathIKResult) -> PathIKResult:
        """``path`` with its manipulability computed, as :meth:`solve_path` would have: the
        same values, since :meth:`manipulability` depends on the configuration alone (it runs
        on its own ``MjData``, not on the solver's)."""
        mu = np.full(len(path.q), np.nan)
        for i, qi in enumerate(path.q):
            if not np.isnan(qi).any():  # solved rows; rows after a failure stay NaN
                mu[i] = self.manipulability(qi)
        return dataclasses.replace(path, manipulability=mu)

    def manipulability(self, q: npt.ArrayLike) -> float:
        """Yoshikawa index :math:`\\sqrt{\\det(J J^T)}` of the 6x7 tcp Jacobian at ``q`` (7,)."""
        self._kinematics(q)  # what fk computes, without building the pose
        mujoco.mj_comPos(self.model, self._data)
        mujoco.mj_jacSite(self.model, self._data, self._jac[:3], self._jac[3:], self._site)
        J = self._jac[:, self._dadr]
        return float(np.sqrt(max(np.linalg.det(J @ J.T), 0.0)))


def seeds_toward(
    p_W: npt.ArrayLike, lower: npt.ArrayLike, upper: npt.ArrayLike
) -> list[np.ndarray]:
    """A few arm configurations aimed at the world point ``p_W`` (3,) [m], for seeding IK.

    Joint 1 is turned to ``atan2(y, x)`` (seeds from home alone found flipped-wrist solutions);
    the rest is ``HOME_Q``, then the same with the wrist (joint 7) turned by +-pi/2, then a
    lower, more bent arm for targets close to the table. Joints 1 and 7 are clipped to the
    limits ``lower`` and ``upper`` (7,) [rad] (e.g. ``PandaIK.lower``, read from the model).
    """
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    p = np.asarray(p_W, dtype=float)
    if p.shape != (3,):
        raise ValueError(f"Expected a point of shape (3,), got {p.shape}")
    base = HOME_Q.copy()
    base[0] = np.clip(np.arctan2(p[1], p[0]), lo[0], hi[0])
    seeds = [base]
    for dq7 in (0.5 * np.pi, -0.5 * np.pi):
        s = base.copy()
        s[6] = np.clip(s[6] + dq7, lo[6], hi[6])
        seeds.append(s)
    low = base.copy()
    low[1], low[3], low[5] = 0.4, -2.2, 2.4
    seeds.append(low)
    return seeds
