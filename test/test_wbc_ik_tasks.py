"""IK task classes (dcm_walking.wbc.ik_tasks): rows, QP assembly, integral state, adding a task."""
from __future__ import annotations

import numpy as np
import pytest

from dcm_walking.wbc import (HARD_TASKS, ComTask, IkTask, TaskRows, WbcReferences, WholeBodyIK,
                             assemble_qp)

from test_wbc_qp_ik import make_cfg, q_stand, robot  # noqa: F401 (pytest fixtures)


def standing_refs(ik, q):
    K = ik.task_jacobians(q)
    return WbcReferences(K.p_world_com, np.zeros(3), K.T_world_lsole, np.zeros(6),
                         K.T_world_rsole, np.zeros(6), K.R_world_torso)


def test_hard_tasks_are_the_paper_eq16_constraints(robot):
    ik = WholeBodyIK(robot, make_cfg())
    assert tuple(t.name for t in ik.tasks if t.hard) == HARD_TASKS
    assert sum(t.dim for t in ik.tasks if t.hard) == 3 + 6 + 6 == ik._nh


def test_assemble_qp_soft_and_hard_rows():
    rng = np.random.default_rng(1)
    n = 8
    J_soft, v_soft, w_soft = rng.normal(size=(3, n)), rng.normal(size=3), np.array([1., 2., 3.])
    J_hard, v_hard = rng.normal(size=(2, n)), rng.normal(size=2)
    w_sel, v_sel = np.array([4., 5.]), np.array([0.3, -0.1])
    rows = [TaskRows('hard', slice(0, n), J_hard, v_hard, None, {}, True),
            TaskRows('soft', slice(0, n), J_soft, v_soft, w_soft, {}, True),
            TaskRows('selector', slice(6, 8), None, v_sel, w_sel, {}, False)]
    H, g, A, b = assemble_qp(rows, n)
    S = np.zeros((2, n))
    S[:, 6:8] = np.eye(2)
    # 1/2 sum_i (v_i - J_i nu)^T W_i (v_i - J_i nu) = 1/2 nu^T H nu + g^T nu + const
    np.testing.assert_allclose(H, J_soft.T @ np.diag(w_soft) @ J_soft + S.T @ np.diag(w_sel) @ S,
                               atol=1e-12)
    np.testing.assert_allclose(g, -J_soft.T @ (w_soft * v_soft) - S.T @ (w_sel * v_sel),
                               atol=1e-12)
    np.testing.assert_array_equal(A, J_hard)
    np.testing.assert_array_equal(b, v_hard)
    # a hard task over a column subset is refused (the constraint rows span all of nu)
    with pytest.raises(ValueError, match='full-width'):
        assemble_qp([TaskRows('bad', slice(6, 8), None, v_sel, None, {}, True)], n)


def test_com_task_integral_kept_only_on_commit(robot, q_stand):
    ik = WholeBodyIK(robot, make_cfg())
    K = ik.task_jacobians(q_stand)
    refs = standing_refs(ik, q_stand)
    refs.p_world_com = K.p_world_com - np.array([0.01, 0.0, 0.0])   # 1 cm error along x
    task = ComTask(kp=(50.0,) * 3, ki=(100.0,) * 3, dt=0.01, integral_limit=0.02)
    v0 = task.rows(K, q_stand, refs).v_des
    np.testing.assert_allclose(task.rows(K, q_stand, refs).v_des, v0)   # not committed
    # -K^p e - K^i (e dt) with e = +0.01 m along x
    np.testing.assert_allclose(v0, [-50 * 0.01 - 100 * 0.01 * 0.01, 0, 0], atol=1e-12)
    task.commit()
    v1 = task.rows(K, q_stand, refs).v_des
    np.testing.assert_allclose(v1, [-50 * 0.01 - 100 * 0.02 * 0.01, 0, 0], atol=1e-12)
    task.reset()
    np.testing.assert_allclose(task.rows(K, q_stand, refs).v_des, v0)


def test_base_orientation_task_off_without_reference(robot, q_stand):
    ik = WholeBodyIK(robot, make_cfg())
    K = ik.task_jacobians(q_stand)
    base = [t for t in ik.tasks if t.name == 'base'][0]
    assert base.rows(K, q_stand, standing_refs(ik, q_stand)) is None


class ElbowVelocityTask(IkTask):
    """A soft task of the test: the left elbow at a constant velocity."""
    name = 'l_elbow'

    def __init__(self, col, sdot_des, weight):
        self.col, self.sdot_des, self.weight = col, sdot_des, weight

    def rows(self, K, q, refs):
        return TaskRows(self.name, slice(self.col, self.col + 1), None,
                        np.array([self.sdot_des]), np.array([self.weight]), {}, True)


def test_adding_a_task_is_one_class(robot, q_stand):
    """A new soft task appended to WholeBodyIK.tasks is obeyed; the hard tasks still hold."""
    cfg = make_cfg()
    col = 6 + cfg.controlled_joints.index('l_elbow')
    ik = WholeBodyIK(robot, cfg)
    ik.reset(q_stand)
    refs = standing_refs(ik, q_stand)
    assert ik.set_input(refs) is None
    ik.advance()
    assert abs(ik.output().nu[col]) < 1e-3          # standing still: the elbow does not move
    ik.reset(q_stand)
    ik.tasks = ik.tasks + (ElbowVelocityTask(col, 0.5, 1e3),)
    assert ik.set_input(refs) is None
    ik.advance()
    out = ik.output()
    assert out.status == 'solved'
    assert out.nu[col] == pytest.approx(0.5, abs=5e-3)
    assert out.task_residuals['l_elbow'] < 5e-3
    assert max(out.task_residuals[t] for t in HARD_TASKS) < ik.cfg.residual_tolerance
