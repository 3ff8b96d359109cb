"""The robot's heading (world yaw of its forward axis) from the IMU orientation, for the
planner's heading hold (planning/heading.py). iCub's IMU sits on root_link, whose x axis points
backward; the forward axis in the IMU frame comes from the URDF's fixed IMU mounting."""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from dcm_walking.robot.icub import BASE, BASE_YAW_OFFSET, IMU, IcubModel


def heading_from_rotation(R_world_frame: np.ndarray, forward_in_frame: np.ndarray) -> float:
    """World yaw of a body's forward axis (given in the body frame), projected on the floor."""
    f = np.asarray(R_world_frame, float) @ np.asarray(forward_in_frame, float)
    if math.hypot(f[0], f[1]) < 1e-6:
        raise ValueError("heading_from_rotation: forward axis is vertical")
    return math.atan2(f[1], f[0])


class ImuHeading:
    """``heading(q_xyzw)``: the robot's world heading [rad] from the IMU frame's orientation."""

    def __init__(self, robot: IcubModel) -> None:
        m = robot.model
        R_base_imu = (m.frames[m.getFrameId(BASE)].placement.inverse()
                      * m.frames[m.getFrameId(IMU)].placement).rotation
        # the robot's forward axis (root_link's -x) in the IMU frame
        self.forward_in_imu = R_base_imu.T @ np.array([math.cos(BASE_YAW_OFFSET),
                                                       math.sin(BASE_YAW_OFFSET), 0.0])
        self.up_in_imu = R_base_imu.T @ np.array([0.0, 0.0, 1.0])   # the pelvis' vertical axis

    def tilt(self, q_xyzw) -> float:
        """Angle [rad] between the pelvis' vertical axis and the world's (0 upright); ValueError
        as heading()."""
        R = self._rotation(q_xyzw)
        return math.acos(min(1.0, max(-1.0, float((R @ self.up_in_imu)[2]))))

    def heading(self, q_xyzw) -> float:
        """Raises ValueError for a non-finite or non-unit quaternion (norm outside 0.5-1.5) and
        for an IMU whose forward axis points straight up or down."""
        return heading_from_rotation(self._rotation(q_xyzw), self.forward_in_imu)

    @staticmethod
    def _rotation(q_xyzw) -> np.ndarray:
        q = np.asarray(q_xyzw, float).reshape(4)
        if not np.isfinite(q).all():
            raise ValueError('orientation is not finite')
        n = float(np.linalg.norm(q))
        if not 0.5 < n < 1.5:
            raise ValueError('orientation is not a unit quaternion (norm %.3g)' % n)
        return pin.Quaternion(q[3], q[0], q[1], q[2]).normalized().matrix()
