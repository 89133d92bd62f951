"""One step of mink's differential IK, assembled for the Panda's one problem: the same arrays.

:class:`reorient.planning.ik.PandaIK` iterates ``mink.solve_ik`` with a ``FrameTask`` on the
tcp, a ``PostureTask`` toward the seed, a ``ConfigurationLimit`` and the fingers frozen by a
``DofFreezingTask`` as an equality constraint, solved by daqp through qpsolvers. mink builds that
quadratic program for any model and any list of tasks, and most of its ~120 us per step went to
that generality (task lists, constraint objects, qpsolvers' problem checks), not to the
arithmetic; rigid planning spent about half its time in those steps (docs/speed.md).

:class:`DiffIKStep` builds the same program for this one model and these four objects, with the
same operations in the same order (mink's own compiled SE(3) functions for the frame task's
error and Jacobian, the same stacking, the same daqp call), so that each step is the one
``mink.solve_ik`` followed by ``Configuration.integrate_inplace`` takes, bit for bit
(``tests/test_ik.py`` compares them on random configurations and targets), in 42 us against
mink's 120 (a whole solve in 45% of the time). The task objects stay the parameters' one source
(costs, gains, damping, limits): change them there. Where mink's compiled functions are missing
(``mink.lie._lie_ops_c``, a private module of the pinned mink 1.3.0), :data:`AVAILABLE` is False
and the IK calls mink itself.
"""

from __future__ import annotations

from ctypes import c_int

import daqp
import mink
import mujoco
import numpy as np

try:  # mink's compiled SE(3) operations, which its FrameTask itself calls when present
    from mink.lie import _lie_ops_c as _se3
except ImportError:  # pragma: no cover - a mink build without them: mink.solve_ik is used
    _se3 = None  # type: ignore[assignment]

#: Whether :class:`DiffIKStep` can reproduce mink's step (its compiled SE(3) operations exist).
AVAILABLE = _se3 is not None
#: daqp's bound of an absent lower limit and its code of an equality row (as qpsolvers passes).
_NO_LOWER = -1e30
_EQUALITY = 5
#: mink's global Levenberg-Marquardt damping of ``solve_ik`` (its default).
_GLOBAL_DAMPING = 1e-12


class DiffIKStep:
    """The differential IK step of ``mink.solve_ik(configuration, [frame_task, posture_task],
    dt=1, solver="daqp", limits=[limit], constraints=[freeze])`` and its integration, for a model
    whose joints are all hinges or slides (the robot without objects).

    Args:
        model: The robot's model.
        frame_task: The tcp's ``mink.FrameTask`` (its costs, gain and damping; a site frame).
        posture_task: The ``mink.PostureTask`` toward the seed.
        limit: The ``mink.ConfigurationLimit``.
        freeze: The ``mink.DofFreezingTask`` of the fingers (the equality constraint).
        site: The tcp site's id.
        configuration: A ``mink.Configuration`` of ``model`` (the frozen dofs' constant rows
            are read through it).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        frame_task: mink.FrameTask,
        posture_task: mink.PostureTask,
        limit: mink.ConfigurationLimit,
        freeze: mink.DofFreezingTask,
        site: int,
        configuration: mink.Configuration,
    ) -> None:
        hinge_or_slide = (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)
        if model.nq != model.nv or not np.isin(model.jnt_type, hinge_or_slide).all():
            raise ValueError("DiffIKStep expects a model of hinge and slide joints only")
        if limit.projection_matrix is None:
            raise ValueError("DiffIKStep expects a model with limited joints")
        self.model, self.data, self.site = model, mujoco.MjData(model), site
        self.frame_task, self.posture_task = frame_task, posture_task
        nv = model.nv
        self._nv = nv
        self._jac = np.empty((6, nv))
        # The stacked weighted Jacobians and errors: the frame task's 6 rows are refilled each
        # step, the posture task's (its cost times its Jacobian, the identity: no free joint to
        # zero) are constant.
        self._W = np.vstack([np.zeros((6, nv)), posture_task.cost[:, None] * np.eye(nv)])
        self._e = np.zeros(6 + nv)
        self._frame_cost = frame_task.cost[:, None]
        self._limit = limit
        P = limit.projection_matrix
        A = freeze.compute_jacobian(configuration)  # constant rows of the frozen dofs
        b = -freeze.gain * freeze.compute_error(configuration)  # zero: no velocity
        self._mineq = 2 * P.shape[0]
        m_all = self._mineq + A.shape[0]
        self._A = np.vstack([np.vstack([P, -P]), A])
        self._b_eq = b
        self._lower_bounds = np.full(m_all, _NO_LOWER)
        self._sense = np.zeros(m_all, dtype=c_int)
        self._sense[self._mineq :] = _EQUALITY

    def kinematics(self, q: np.ndarray) -> None:
        """Set the configuration ``q`` (nq,) and compute what the step and the errors read
        (``mj_kinematics`` and ``mj_comPos``, as ``mink.Configuration.update``)."""
        self.data.qpos[:] = q
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)

    def step(self, target: np.ndarray, posture: np.ndarray) -> np.ndarray:
        """The next configuration (nq,) from the current one (:meth:`kinematics`) toward the
        frame target ``target`` (mink's ``wxyz_xyz``, (7,)) with posture target ``posture``.

        Raises:
            mink.NoSolutionFound: If daqp finds no solution (as ``mink.solve_ik``).
        """
        assert _se3 is not None
        m, d, nv, ft, pt = self.model, self.data, self._nv, self.frame_task, self.posture_task
        q = d.qpos
        xmat, xpos = d.site_xmat[self.site], d.site_xpos[self.site]
        frame = _se3.xmat_xpos_to_wxyz_xyz(xmat, xpos)
        mujoco.mj_jacSite(m, d, self._jac[:3], self._jac[3:], self.site)
        J_body = _se3.se3_rotation_adjoint_from_xmat(xmat) @ self._jac
        error = _se3.se3_rminus(target, frame)
        J = -_se3.se3_jlog(_se3.se3_inverse_multiply(target, frame)) @ J_body
        W, e = self._W, self._e
        e[:6] = e_frame = ft.cost * (-ft.gain * error)
        mu = ft.lm_damping * float(e_frame @ e_frame)
        e[6:] = e_posture = pt.cost * (-pt.gain * (q - posture))  # a hinge's q - q* is q ominus q*
        mu += pt.lm_damping * float(e_posture @ e_posture)
        W[:6] = self._frame_cost * J
        H = W.T @ W
        c = -(e @ W)
        H.flat[:: nv + 1] += _GLOBAL_DAMPING + mu
        lim, idx, k = self._limit, self._limit.indices, self._mineq // 2
        upper = np.empty(len(self._A))
        upper[:k] = lim.gain * (lim.upper - q)[idx]
        upper[k : self._mineq] = lim.gain * (q - lim.lower)[idx]
        upper[self._mineq :] = self._b_eq
        dq, _, flag, _ = daqp.solve(H, c, self._A, upper, self._lower_bounds, self._sense)
        if flag <= 0:
            raise mink.NoSolutionFound("daqp")
        q_next = q.copy()
        mujoco.mj_integratePos(m, q_next, dq, 1.0)
        return q_next
