"""DCM-based step adjustment (beyond the paper; after Englsberger et al. 2015, Khadiv et al. 2016
and the authors' later work): the landing of the foot in swing moves with the measured DCM error.

In single support the ZMP stays on the stance foot r and the LIPM DCM diverges from it,
xi(t') = r + (xi(t) - r) exp(omega (t' - t)). A DCM error e = xi_measured(t) - xi_ref(t) grows
to e exp(omega (tau - t)) by tau, the end of the step (eq. (5)-(6): the DS midpoint after the
impact). Moving the next footstep, and every later one, by

    delta = e exp(omega (tau - t))                                                    (SA-1)

(of the part of e beyond a deadband, see below)
shifts the eq. (5) recursion by delta from the next step on (it is linear in the ZMPs), so
xi_eos' = xi_eos + delta and, by eq. (6), the new reference passes through the measured DCM at
t: xi_ref'(t) = r + (xi_eos + delta - r) exp(omega (t - tau)) = xi_ref(t) + e. The plan absorbs
the push and the robot steps it out; the DCM law (eq. (7) / (9)-(12)) handles what the step
limits clip off.

An error the stance foot's ZMP can still absorb is left to the DCM law (ankle_share > 0): a
ZMP held d further from the plan over the time T left to tau moves the end-of-step DCM by
-(exp(omega T) - 1) d, so along each axis of the stance sole the deadband grows by

    ankle_share x room x (1 - exp(-omega T))                                          (SA-2)

with room the distance from the planned ZMP to the sole's edge in the error's direction: early
in a swing the ankle can take a few cm, at its end nothing.

The step timing adapts in three ways. When the step limits clip the landing, the impact may come
earlier (max_time_cut > 0): with the impact and tau c earlier, moving the landing by

    delta(c) = e exp(omega (tau - c - t)) - E (1 - exp(-omega c)),   E = xi_eos - r     (SA-3)

again puts the new reference through the measured DCM (eq. (6) with tau - c): a shorter step
lets the error grow less and travels less. The cut is the one whose clipped landing leaves the
least error (Khadiv et al. 2016 optimise the landing and exp(omega T) together; here a 0.01 s
grid). And on early contact (touchdown_force > 0): a swing foot the ground
already carries is landed where it is, at once, and the plan goes on from there (the DS cubic
from the DCM state at that time, then eq. (5)-(6) with every later step earlier by the time
saved): the DCM law and the step adjustment then work with the support the robot has. And on
late contact (hold_force > 0): while the foot that landed last has carried nothing since its
planned impact, the other foot does not lift off; the double support restarts at each reference
tick, up to max_hold (a push towards the stance side rolls the robot onto that sole's outer edge,
which holds the landing foot above the floor; lifting the stance foot then drops the robot).

Limits, in the stance sole frame: the landing stays within [-max_backward, max_forward] ahead
of the stance foot and within [min_width, max_width] beside it (the feet never cross). Errors below the deadband leave the
plan alone, and only the part beyond it is stepped out. The shipped deadband is 0: every
(low-passed) error is stepped out, so normal tracking errors move every landing a little; a
deadband of a few cm kept the error of a 60 N push under it until the swing was too late to
move (params/dcm_walking.yaml, docs/results.md#pushes).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Optional, Tuple

import numpy as np

__all__ = ["StepAdjustmentConfig", "ankle_room", "landing_and_cut", "landing_shift"]


@dataclass(frozen=True)
class StepAdjustmentConfig:
    enabled: bool
    deadband: float             #: [m] the part of the DCM error stepped out is beyond this, per axis of
    #: the stance sole frame: lateral (and along the sole, see forward_deadband / backward_deadband)
    min_remaining_swing: float  #: [s] the swing foot is not retargeted later than this before impact
    max_forward: float          #: [m] landing ahead of the stance sole (stance frame x), at most
    max_backward: float         #: [m] landing behind the stance sole, at most
    min_width: float            #: [m] landing beside the stance sole (stance frame |y|), at least
    max_width: float            #: [m] ... and at most
    filter_time_constant: float = 0.0  #: [s] low-pass of the DCM error (planner_tick.py), 0: none
    forward_deadband: Optional[float] = None  #: [m] the same along the stance sole's +x (None: = deadband)
    backward_deadband: Optional[float] = None  #: [m] ... and along its -x (None: = deadband)
    ankle_share: float = 0.0    #: share of the stance sole's room around the planned ZMP left to the
    #: DCM law: each axis's deadband grows by ankle_share x room x (1 - exp(-omega (tau - t))), the
    #: error a ZMP moved that far could still absorb by the end of the step (SA-2); 0: none
    touchdown_force: float = 0.0   #: [N] early touchdown (step timing): a foot in swing whose measured
    #: normal force is above this lands where it is, and the plan goes on from there, earlier
    #: (WalkingPlanner.touch_down); 0: off
    touchdown_margin: float = 0.05  #: [s] ... only further than this from the swing's lift-off and
    #: from its planned impact
    liftoff_force: Optional[float] = None  #: [N] ... and only once the swing foot has carried at most
    #: this since its lift-off (it has left the ground; a foot unloading slowly in the double support
    #: is not airborne at touchdown_force); None: touchdown_force
    liftoff_time: float = 0.0   #: [s] ... for at least this long (a contact bouncing for a tick as the
    #: foot unloads is not a lift-off); 0: one measurement
    touchdown_at_measured: bool = False  #: the landed footprint is the swing sole's measured pose
    #: relative to the stance sole (joint kinematics), put on the plan's stance footprint; False:
    #: the swing reference's pose at the reference tick (up to reference_period after the contact:
    #: a foot loaded short of its reference is then dragged on to it)
    hold_force: float = 0.0     #: [N] late touchdown (step timing): in a double support, while the
    #: foot that landed last has not carried more than this since its impact, the other one does
    #: not lift off (WalkingPlanner.hold_landing; a robot rolled onto its stance sole's edge holds
    #: the landing foot above the floor); 0: off
    max_hold: float = 0.0       #: [s] ... for at most this long after the planned impact
    hold_edge: float = 0.0      #: [m] ... and only while the measured ZMP is within this of the stance
    #: sole's outer edge (the robot rolled onto it; a landing foot slow to load while the ZMP is
    #: elsewhere, e.g. after a backward push, is not held)
    max_time_cut: float = 0.0   #: [s] step timing (SA-3): the impact may come up to this much earlier
    #: when the step limits clip the landing; 0: the planned timing
    time_cut_cost: float = 0.0  #: [m/s] ... a cut of c is taken only if it absorbs more than
    #: time_cut_cost x c more of the error than the landing alone

    def __post_init__(self) -> None:
        for name in ("enabled", "touchdown_at_measured"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"StepAdjustmentConfig.{name} must be true or false")
        for f in fields(self):
            optional = ("forward_deadband", "backward_deadband", "liftoff_force")
            if f.name in ("enabled", "touchdown_at_measured") or (
                    f.name in optional and getattr(self, f.name) is None):
                continue
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ValueError(f"StepAdjustmentConfig.{f.name} must be a finite number >= 0, got {v!r}")
        if (self.touchdown_force > 0.0 and self.liftoff_force is not None
                and self.liftoff_force > self.touchdown_force):
            raise ValueError("StepAdjustmentConfig.liftoff_force must be at most touchdown_force "
                             f"({self.touchdown_force!r}), got {self.liftoff_force!r}")
        if self.ankle_share > 1.0:
            raise ValueError("StepAdjustmentConfig.ankle_share must be in [0, 1] (a share of the sole), "
                             f"got {self.ankle_share!r}")
        if not self.min_width < self.max_width:
            raise ValueError("StepAdjustmentConfig: min_width must be < max_width")

    @property
    def needs_soles(self) -> bool:
        """The measured sole poses are used: touchdown_at_measured, and the late touchdown's edge test."""
        return self.touchdown_at_measured or self.hold_force > 0.0

    @property
    def needs_zmp(self) -> bool:
        """The measured ZMP is used: the late touchdown's edge test (hold_edge)."""
        return self.hold_force > 0.0


def ankle_room(foot, r_stance, e_stance) -> np.ndarray:
    """Per axis of the stance sole frame, how far the ZMP can move from the planned one r_stance
    (in that frame) towards the DCM error e_stance before it leaves the sole, >= 0. (SA-2): a ZMP
    held d further over the T left to the end of the step moves the DCM there by
    -(exp(omega T) - 1) d, so an error e with |e| <= room (1 - exp(-omega T)) needs no step."""
    x = foot.foot_front - r_stance[0] if e_stance[0] > 0.0 else foot.foot_back + r_stance[0]
    half = 0.5 * foot.foot_width
    y = half - r_stance[1] if e_stance[1] > 0.0 else half + r_stance[1]
    return np.maximum(np.array([x, y]), 0.0)


def landing_shift(cfg: StepAdjustmentConfig, omega: float, t: float, tau: float,
                  xi_measured, xi_ref, p_world_landing, p_world_stance, yaw_world_stance: float,
                  swing_side: str, foot=None, p_world_zmp=None) -> Optional[np.ndarray]:
    """The world-frame shift (2,) of the landing and later footsteps, eq. (SA-1) clipped to the
    step limits; None when the DCM error is within the deadbands (or the limits leave nothing).
    foot (FootGeometryConfig) and p_world_zmp (the planned ZMP on the stance sole) give the ankle
    room of (SA-2) when cfg.ankle_share > 0."""
    out = landing_and_cut(cfg, omega, t, tau, xi_measured, xi_ref, p_world_landing, p_world_stance,
                          yaw_world_stance, swing_side, foot, p_world_zmp)
    return None if out is None else out[0]


def landing_and_cut(cfg: StepAdjustmentConfig, omega: float, t: float, tau: float,
                    xi_measured, xi_ref, p_world_landing, p_world_stance, yaw_world_stance: float,
                    swing_side: str, foot=None, p_world_zmp=None, E_eos=None, max_cut: float = 0.0
                    ) -> Optional[Tuple[np.ndarray, float]]:
    """(shift, cut): landing_shift's shift, and with E_eos (xi_eos - r of the step) and
    max_cut > 0 [s] the step timing of (SA-3): the impact cut earlier by at most max_cut (the
    shift is then the one for that timing); None when nothing moves."""
    e = np.asarray(xi_measured, float)[:2] - np.asarray(xi_ref, float)[:2]
    if not np.all(np.isfinite(e)):
        return None
    c, s = math.cos(yaw_world_stance), math.sin(yaw_world_stance)
    R = np.array([[c, -s], [s, c]])
    # the part of the error beyond the deadbands, per axis of the stance sole frame (continuous
    # at the deadband: no step on noise)
    e_s = R.T @ e
    fwd = cfg.deadband if cfg.forward_deadband is None else cfg.forward_deadband
    bwd = cfg.deadband if cfg.backward_deadband is None else cfg.backward_deadband
    db = np.array([fwd if e_s[0] > 0.0 else bwd, cfg.deadband])
    grow = math.exp(omega * max(tau - t, 0.0))
    stance = np.asarray(p_world_stance, float)[:2]
    if cfg.ankle_share > 0.0 and foot is not None and p_world_zmp is not None:     # (SA-2)
        r_s = R.T @ (np.asarray(p_world_zmp, float)[:2] - stance)
        db = db + cfg.ankle_share * ankle_room(foot, r_s, e_s) * (1.0 - 1.0 / grow)
    beyond = np.sign(e_s) * np.maximum(np.abs(e_s) - db, 0.0)
    if not np.any(beyond):
        return None
    landing = np.asarray(p_world_landing, float)[:2]
    if max_cut > 0.0 and E_eos is not None:
        cut, shift = _time_cut(cfg, omega, t, tau, R, landing, R @ beyond, np.asarray(E_eos, float),
                               stance, swing_side, max_cut)
    else:
        cut, shift = 0.0, _clipped(cfg, R, landing, R @ beyond * grow, stance, swing_side)
    if float(np.linalg.norm(shift)) < 1e-4 and cut == 0.0:
        return None
    return shift, cut


def _clipped(cfg, R, landing, delta, stance, swing_side) -> np.ndarray:
    """The landing's shift towards landing + delta, within the step limits (stance sole frame)."""
    d = R.T @ (landing + delta - stance)        # wanted landing in the stance sole frame
    d[0] = min(max(d[0], -cfg.max_backward), cfg.max_forward)
    sign = 1.0 if swing_side == "left" else -1.0   # the left foot lands on the stance's +y side
    d[1] = sign * min(max(sign * d[1], cfg.min_width), cfg.max_width)
    return R @ d + stance - landing


def _time_cut(cfg, omega, t, tau, R, landing, e, E, stance, swing_side, max_cut):
    """(cut, shift) of (SA-3): with the impact and tau c earlier, the end-of-step DCM through the
    measured one is r + (xi - r) exp(omega (tau - c - t)), so the landing moves by

        delta(c) = e exp(omega (tau - c - t)) - E (1 - exp(-omega c)),   E = xi_eos - r   (SA-3)

    (c = 0: (SA-1)). Of the cuts 0, 0.01, ... <= max_cut, the one whose clipped landing leaves the
    least error, |delta(c) - shift(c)| + time_cut_cost x c (the error not stepped out: the DCM law
    has it at the end of the step)."""
    best = None
    for c in np.arange(0.0, max_cut + 1e-9, 0.01):
        delta = e * math.exp(omega * max(tau - c - t, 0.0)) - E * (1.0 - math.exp(-omega * c))
        shift = _clipped(cfg, R, landing, delta, stance, swing_side)
        cost = float(np.linalg.norm(delta - shift)) + cfg.time_cut_cost * c
        if best is None or cost < best[0] - 1e-9:
            best = (cost, float(c), shift)
    return best[1], best[2]
