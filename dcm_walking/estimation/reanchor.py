"""Re-anchoring the estimate to the plan at the stance foot (our addition to the paper).

Legged odometry (legged_odometry.py) keeps the stance foot where kinematics put it at the last
contact switch; the planner keeps its own footprints. Every landing error (the swing foot lands
1-2 cm off its planned pose) and every estimation error at a switch moves the two frames apart,
and the drift grows with the number of steps. The DCM controller compares the estimated DCM
with the planned one, so a drift of d looks like a DCM error of d: it pushes the CoM by d
relative to the real feet, and after 20-40 s of walking the ZMP the controller asks for is off
the foot (measured: falls after 20-45 s at any speed, even 0.1 m/s).

What matters for balance is the DCM relative to the foot the robot stands on. So every world
quantity of the estimate is mapped by the planar rigid transform

    A = T_plan_stance * T_est_stance^-1        (rotation about z and translation in x, y)

that takes the estimated stance sole onto its planned pose: DCM, CoM, ZMP, base and soles are
then expressed in the planner's frame, exact relative to the stance foot. A changes only at a
contact switch (both soles are fixed during a stance), where it jumps by that step's landing
error: the controller sees the real foot placement error at once, as a DCM error relative to the
new support, instead of a slow drift.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin

from dcm_walking.estimation.legged_odometry import _yaw
from dcm_walking.estimation.state_estimator import StateEstimate


def planar_transform(stance_est: pin.SE3, stance_plan_xyyaw) -> pin.SE3:
    """A with A * (planar part of stance_est) = planned sole pose (x, y, yaw); z untouched."""
    yaw_e = _yaw(stance_est.rotation)
    x, y, yaw = (float(v) for v in stance_plan_xyyaw)
    T_plan = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, yaw), np.array([x, y, 0.0]))
    T_est = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, yaw_e),
                    np.array([stance_est.translation[0], stance_est.translation[1], 0.0]))
    return T_plan * T_est.inverse()


def reanchor(est: StateEstimate, A: pin.SE3) -> StateEstimate:
    """The estimate with every world quantity mapped by A (a rotation about z + planar shift)."""
    R, t = A.rotation, A.translation
    R2, t2 = R[:2, :2], t[:2]
    b = est.base
    T_wb = A * b.T_world_base
    q = b.q.copy()
    q[:7] = pin.SE3ToXYZQUAT(T_wb)
    base = dataclasses.replace(b, q=q, T_world_base=T_wb, v_world_base=R @ b.v_world_base,
                               w_world_base=R @ b.w_world_base, T_world_stance=A * b.T_world_stance)
    z = est.zmp
    zmp = dataclasses.replace(z, p_world_zmp=R2 @ z.p_world_zmp + t2,
                              cop_left=R2 @ z.cop_left + t2, cop_right=R2 @ z.cop_right + t2)
    return dataclasses.replace(est, base=base, p_world_com=R @ est.p_world_com + t,
                               v_world_com=R @ est.v_world_com, xi=R2 @ est.xi + t2,
                               xi_step=R2 @ est.xi_step + t2, zmp=zmp,
                               T_world_lsole=A * est.T_world_lsole,
                               T_world_rsole=A * est.T_world_rsole)
