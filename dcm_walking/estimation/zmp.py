"""Measured ZMP from the two foot F/T sensors.

Input convention (iCub, docs/design.md, MuJoCo iCub model facts, as published by sim_bridge on /ft/{l,r}_foot/wrench): each foot
sensor gives the wrench [f (3), tau (3)] that the foot (the URDF child link, below the sensor)
applies on the leg (the parent) -- the URDF's ``measure_direction child_to_parent`` -- expressed in
the sensor frame (`l_foot_ft_sensor`, `r_foot_ft_sensor`, whose z axis points down), torque about
the sensor frame origin. Standing, Fz is negative (about -158 N per foot for iCub).

Quasi-static balance of the foot below the sensor (its acceleration is neglected):
    w_ground_on_foot = - w_leg_on_foot - w_gravity_on_foot = w_sensor - w_gravity_on_foot,
so the ground reaction is the sensor wrench moved to the world, minus the weight of the
foot link(s) below the sensor (from the URDF inertias; pinocchio stores the inertia of the child
link of a fixed joint on that joint's frame). The CoP of each foot in contact is computed in the
horizontal plane through its sole frame origin; the ZMP is their normal-force-weighted mean.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from dcm_walking.control.polygon import foot_rectangle, convex_hull, halfspaces


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """3-vector cross product (np.cross is ~20x slower for single vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


class ZmpValidity(str, enum.Enum):
    OK = 'ok'
    NO_CONTACT = 'no_contact'                #: no foot above the normal-force threshold
    OUTSIDE_SUPPORT = 'outside_support'      #: farther than support_margin outside the hull
    FROZEN = 'frozen'                        #: bit-identical wrenches for frozen_ticks ticks


@dataclass(frozen=True)
class ZmpEstimatorConfig:
    """Suggested: gravity 9.81, contact_force_threshold 20.0 (iCub weighs 324 N),
    support_margin 0.01, frozen_ticks 50 (0.5 s at 100 Hz; 0 disables), compensate_foot_mass True.
    """
    gravity: float                   #: [m/s^2]
    contact_force_threshold: float   #: a foot is in contact if its ground normal force > this [N]
    support_margin: float            #: admissible distance outside the contact hull [m]
    frozen_ticks: int                #: identical raw wrenches this many ticks -> frozen (0 = off)
    compensate_foot_mass: bool       #: subtract the weight of the links below the sensors

    def __post_init__(self):
        if not (np.isfinite(self.gravity) and self.gravity > 0):
            raise ValueError('gravity must be > 0, got %r' % (self.gravity,))
        if not (np.isfinite(self.contact_force_threshold) and self.contact_force_threshold > 0):
            raise ValueError('contact_force_threshold must be > 0, got %r'
                             % (self.contact_force_threshold,))
        if not (np.isfinite(self.support_margin) and self.support_margin >= 0):
            raise ValueError('support_margin must be >= 0, got %r' % (self.support_margin,))
        if not (isinstance(self.frozen_ticks, (int, np.integer)) and self.frozen_ticks >= 0):
            raise ValueError('frozen_ticks must be an int >= 0, got %r' % (self.frozen_ticks,))
        if not isinstance(self.compensate_foot_mass, (bool, np.bool_)):
            raise ValueError('compensate_foot_mass must be a bool, got %r'
                             % (self.compensate_foot_mass,))


def inertia_below_sensor(model: pin.Model, sensor_frame: str) -> pin.Inertia:
    """Spatial inertia, expressed in the sensor frame, of the links rigidly attached below the
    fixed joint `sensor_frame` (pinocchio frames of type FIXED_JOINT descending from it,
    including itself). Raises ValueError if moving joints hang below the sensor."""
    fid = model.getFrameId(sensor_frame)
    if fid >= len(model.frames) or model.frames[fid].name != sensor_frame:
        raise ValueError('frame %r not in the model' % sensor_frame)
    fs = model.frames[fid]
    jid = fs.parentJoint
    total = pin.Inertia.Zero()
    for i, f in enumerate(model.frames):
        if f.parentJoint != jid:
            continue
        k = i
        below = False
        while True:
            if k == fid:
                below = True
                break
            parent = model.frames[k].parentFrame
            if parent == k or model.frames[parent].parentJoint != jid:
                break
            k = parent
        if below and f.type == pin.FrameType.FIXED_JOINT and f.inertia.mass > 0:
            total += (fs.placement.inverse() * f.placement).act(f.inertia)
    for j in range(1, model.njoints):  # child joints of the sensor's joint: are they below it?
        if model.parents[j] == jid:
            jf = [f for f in model.frames if f.type == pin.FrameType.JOINT and
                  f.parentJoint == j]
            for f in jf:
                k = f.parentFrame
                while model.frames[k].parentJoint == jid and k != fid:
                    nk = model.frames[k].parentFrame
                    if nk == k:
                        break
                    k = nk
                if k == fid:
                    raise ValueError('joint %s moves below sensor %s: not a rigid foot'
                                     % (model.names[j], sensor_frame))
    return total


@dataclass
class ZmpEstimate:
    """World frame, planar positions; forces of the ground on each foot."""
    p_world_zmp: np.ndarray      #: measured ZMP (2) [m]; last contact value if no contact
    validity: ZmpValidity
    contact_left: bool
    contact_right: bool
    fz_left: float               #: ground normal force on the left foot (world z) [N]
    fz_right: float
    cop_left: np.ndarray         #: CoP of each foot (2) [m] (nan if not in contact)
    cop_right: np.ndarray
    distance_outside: float      #: signed distance of the ZMP to the contact hull (<0 inside)


class ZmpEstimator:
    """Per tick: set_input(wrench_left, wrench_right, T_world_l_sensor, T_world_r_sensor,
    T_world_lsole, T_world_rsole); advance(); output(). Wrenches in iCub convention (above)."""

    def __init__(self, config: ZmpEstimatorConfig, model: pin.Model, left_sensor_frame: str,
                 right_sensor_frame: str):
        self.config = config
        if config.compensate_foot_mass:
            self.foot_inertia = (inertia_below_sensor(model, left_sensor_frame),
                                 inertia_below_sensor(model, right_sensor_frame))
        else:
            self.foot_inertia = (pin.Inertia.Zero(), pin.Inertia.Zero())
        self._foot_mass = tuple(float(i.mass) for i in self.foot_inertia)
        self._foot_com = tuple(np.array(i.lever) for i in self.foot_inertia)
        self._prev_raw = None
        self._same = 0
        self._last_zmp = np.zeros(2)
        self._inp = None
        self._out = None

    def reset(self) -> None:
        self._prev_raw = None
        self._same = 0
        self._out = None

    def set_input(self, wrench_left, wrench_right, T_world_l_sensor: pin.SE3,
                  T_world_r_sensor: pin.SE3, T_world_lsole: pin.SE3,
                  T_world_rsole: pin.SE3) -> None:
        self._inp = (np.asarray(wrench_left, float), np.asarray(wrench_right, float),
                     T_world_l_sensor, T_world_r_sensor, T_world_lsole, T_world_rsole)

    def ground_wrench(self, side: int, wrench_sensor: np.ndarray, T_world_sensor: pin.SE3):
        """(f, tau about the world origin) of the ground on foot `side` (0 left, 1 right)."""
        R, p = T_world_sensor.rotation, T_world_sensor.translation
        f_s = R @ wrench_sensor[:3]
        tau_s = R @ wrench_sensor[3:] + _cross(p, f_s)
        m = self._foot_mass[side]
        w = np.array([0.0, 0.0, -self.config.gravity * m])
        c = T_world_sensor.act(self._foot_com[side])
        f = f_s - w                      # w_sensor = foot on leg = - leg on foot
        tau = tau_s - _cross(c, w)
        return f, tau

    def advance(self) -> bool:
        if self._inp is None:
            raise RuntimeError('ZmpEstimator.advance() before set_input()')
        wl, wr, Tls, Trs, Tl, Tr = self._inp
        c = self.config
        cops, fzs, contacts = [], [], []
        for side, (w, Ts, Tsole) in enumerate(((wl, Tls, Tl), (wr, Trs, Tr))):
            f, tau = self.ground_wrench(side, w, Ts)
            ps = Tsole.translation
            tau_p = tau - _cross(ps, f)          # moment about the sole origin
            fz = float(f[2])
            contact = fz > c.contact_force_threshold
            if contact:
                cop = ps[:2] + np.array([-tau_p[1], tau_p[0]]) / fz
            else:
                cop = np.full(2, np.nan)
            cops.append(cop)
            fzs.append(fz)
            contacts.append(contact)
        raw = np.concatenate([wl, wr])
        if self._prev_raw is not None and np.array_equal(raw, self._prev_raw):
            self._same += 1
        else:
            self._same = 0
        self._prev_raw = raw
        dist = np.nan
        if not any(contacts):
            validity = ZmpValidity.NO_CONTACT
            zmp = self._last_zmp.copy()
        else:
            wsum = sum(fz for fz, k in zip(fzs, contacts) if k)
            zmp = sum(fz * cp for fz, cp, k in zip(fzs, cops, contacts) if k) / wsum
            rects = []
            for k, T in zip(contacts, (Tl, Tr)):
                if k:
                    yaw = np.arctan2(T.rotation[1, 0], T.rotation[0, 0])
                    rects.append(foot_rectangle(T.translation[0], T.translation[1], yaw, 0.0))
            hull = rects[0] if len(rects) == 1 else convex_hull(np.vstack(rects))
            A, b = halfspaces(hull)
            dist = float(np.max(A @ zmp - b))
            if dist > c.support_margin:
                validity = ZmpValidity.OUTSIDE_SUPPORT
            else:
                validity = ZmpValidity.OK
            self._last_zmp = zmp.copy()
        if c.frozen_ticks > 0 and self._same >= c.frozen_ticks:
            validity = ZmpValidity.FROZEN          # a stuck sensor overrides everything else
        self._out = ZmpEstimate(p_world_zmp=zmp, validity=validity, contact_left=contacts[0],
                                contact_right=contacts[1], fz_left=fzs[0], fz_right=fzs[1],
                                cop_left=cops[0], cop_right=cops[1], distance_outside=dist)
        return True

    def output(self) -> ZmpEstimate:
        if self._out is None:
            raise RuntimeError('ZmpEstimator.output() before advance()')
        return self._out
