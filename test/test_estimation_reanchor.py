"""Re-anchoring the estimate to the plan at the stance foot (dcm_walking/estimation/reanchor.py)."""
import math

import numpy as np
import pinocchio as pin
import pytest

from dcm_walking.estimation.legged_odometry import BaseEstimate
from dcm_walking.estimation.reanchor import planar_transform, reanchor
from dcm_walking.estimation.state_estimator import StateEstimate
from dcm_walking.estimation.zmp import ZmpEstimate, ZmpValidity


def _rz(a):
    return pin.utils.rpyToMatrix(0.0, 0.0, a)


def _estimate(T_stance, T_other, p_com, v_com, xi, zmp):
    T_wb = pin.SE3(_rz(0.3) @ pin.utils.rpyToMatrix(0.02, -0.05, 0.0), np.array([0.1, 0.2, 0.58]))
    q = np.zeros(7 + 3)
    q[:7] = pin.SE3ToXYZQUAT(T_wb)
    base = BaseEstimate(q=q, v=np.zeros(9), T_world_base=T_wb, v_world_base=np.array([0.2, 0.05, 0.0]),
                        w_world_base=np.array([0.0, 0.1, 0.3]), stance='left', T_world_stance=T_stance,
                        stance_switches=3)
    z = ZmpEstimate(p_world_zmp=np.asarray(zmp, float), validity=ZmpValidity.OK, contact_left=True,
                    contact_right=False, fz_left=300.0, fz_right=0.0, cop_left=np.asarray(zmp, float),
                    cop_right=np.array([np.nan, np.nan]), distance_outside=-0.01)
    return StateEstimate(base=base, p_world_com=np.asarray(p_com, float), v_world_com=np.asarray(v_com, float),
                         xi=np.asarray(xi, float), zmp=z, T_world_lsole=T_stance, T_world_rsole=T_other,
                         sdot_used=np.zeros(3), xi_step=np.asarray(xi, float) + [0.01, -0.02])


def test_stance_sole_lands_on_its_planned_pose_and_relative_geometry_is_kept():
    T_stance = pin.SE3(_rz(0.25) @ pin.utils.rpyToMatrix(0.01, 0.02, 0.0), np.array([1.03, 0.12, 0.001]))
    T_other = pin.SE3(_rz(0.2), np.array([0.9, -0.05, 0.0]))
    est = _estimate(T_stance, T_other, [1.05, 0.05, 0.51], [0.2, -0.03, 0.01], [1.1, 0.04], [1.04, 0.1])
    plan = (1.0, 0.07, 0.2)                         # planned left sole (x, y, yaw)
    A = planar_transform(T_stance, plan)
    # A is planar: rotation about z, no z shift
    assert np.allclose(A.rotation[2], [0, 0, 1]) and abs(A.translation[2]) < 1e-15
    out = reanchor(est, A)
    Ts = out.base.T_world_stance
    assert np.allclose(Ts.translation[:2], plan[:2], atol=1e-12)
    assert math.atan2(Ts.rotation[1, 0], Ts.rotation[0, 0]) == pytest.approx(plan[2], abs=1e-12)
    assert Ts.translation[2] == pytest.approx(T_stance.translation[2], abs=1e-15)   # height kept
    assert np.allclose(out.T_world_lsole.homogeneous, Ts.homogeneous)
    # every quantity relative to the stance sole is unchanged (the point of re-anchoring)
    for a, b in ((est.p_world_com, out.p_world_com),):
        assert np.allclose(T_stance.actInv(a), Ts.actInv(b), atol=1e-12)
    for a2, b2 in ((est.xi, out.xi), (est.xi_step, out.xi_step), (est.zmp.p_world_zmp, out.zmp.p_world_zmp)):
        a3, b3 = np.r_[a2, 0.0], np.r_[b2, 0.0]
        assert np.allclose(T_stance.actInv(a3)[:2], Ts.actInv(b3)[:2], atol=1e-12)
    assert np.allclose((T_stance.inverse() * est.T_world_rsole).homogeneous,
                       (Ts.inverse() * out.T_world_rsole).homogeneous, atol=1e-12)
    assert np.allclose((T_stance.inverse() * est.base.T_world_base).homogeneous,
                       (Ts.inverse() * out.base.T_world_base).homogeneous, atol=1e-12)
    # velocities rotate with the frame; q carries the new base pose
    assert np.allclose(out.v_world_com, A.rotation @ est.v_world_com)
    assert np.allclose(out.base.w_world_base, A.rotation @ est.base.w_world_base)
    assert np.allclose(pin.XYZQUATToSE3(out.base.q[:7]).homogeneous, out.base.T_world_base.homogeneous)
    # the DCM stays x + xdot / omega for the mapped quantities (linear map commutes)
    omega = 4.39
    xi_in = est.p_world_com[:2] + est.v_world_com[:2] / omega
    xi_out = out.p_world_com[:2] + out.v_world_com[:2] / omega
    assert np.allclose(A.rotation[:2, :2] @ xi_in + A.translation[:2], xi_out, atol=1e-12)


def test_identity_when_estimate_and_plan_agree():
    T_stance = pin.SE3(_rz(0.1), np.array([0.5, 0.07, 0.0]))
    A = planar_transform(T_stance, (0.5, 0.07, 0.1))
    assert np.allclose(A.homogeneous, np.eye(4), atol=1e-12)
