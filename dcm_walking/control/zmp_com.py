"""ZMP-CoM controller, paper eq. (13), with the walking/standing gain schedule of Sec. IV:

    xdot* = xdot_ref - K_zmp (r_zmp_ref - r_zmp) + K_com (x_ref - x),
    K_com > omega I_2,   0_2 < K_zmp < omega I_2.

x* (the "integrated signal" the IK's CoM task tracks, Sec. III-C) is the time integral of xdot*.
Gains are scheduled between a standing and a walking set; each switch starts a minimum-jerk
blend (s = 10 tau^3 - 15 tau^4 + 6 tau^5) from the gains in use at that instant to the new set,
so the gains are C2 in time whenever a blend runs to completion.

The walking K_zmp is further scheduled on the planned walking speed v (set_planned_speed; the
pipeline takes planned_speed(): the highest mean speed of the DCM reference over a window
anywhere in the plan ahead):
K_zmp = slow_walking_k_zmp for v <= v_lo, walking_k_zmp for v >= v_hi, linear in between
(k_zmp_speed_range = (v_lo, v_hi)), and the walking K_zmp in use moves towards that value by at
most k_zmp_rate_limits = (rise, fall) per second: no step in the gains, and the gain stays up
while a stop from a fast walk takes its last steps. The paper (Sec. IV-B, Exp. 2) meets both
sides of this:
fast walking needs a high K_zmp to track the fast ZMP variations, and a high K_zmp raises the
robot's oscillations. The schedule gives each its gain.

Also here: StableDcmModel, the CoM reference obtained by integrating the stable part of the LIPM
(3), xdot_ref = omega (xi_ref - x_ref), as walking-controllers does; an alternative to the
planner's CoM reference.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple

import numpy as np

from dcm_walking.control.lipm import as_vec2, lipm_omega, min_jerk


@dataclass(frozen=True)
class ZmpComConfig:
    """Parameters of eq. (13) and of the gain schedule.

    Suggested (omega = 4.30 at z0 = 0.53): dt 0.01, com_height 0.53, gravity 9.81,
    walking_k_zmp (1.0, 1.0), walking_k_com (5.0, 5.0), standing_k_zmp (0.5, 0.5),
    standing_k_com (4.5, 4.5), gain_transition_duration 1.0, slow_walking_k_zmp = walking_k_zmp
    (no speed schedule), k_zmp_speed_range (0.22, 0.28), k_zmp_speed_window 2.0,
    k_zmp_rate_limits (50.0, 0.25).
    Caution: the measured ZMP reacts to the derivative of the commanded CoM velocity; at
    100 Hz with a stiff whole-body layer (CoM velocity lag tau), K_zmp / (tau omega^2) must stay
    below ~1 or the sampled loop oscillates (tests: tau 0.05 s, K_zmp 1).
    """
    dt: float                              #: control period [s] (integration of x*)
    com_height: float                      #: LIPM height z0 [m]
    gravity: float                         #: [m/s^2]
    walking_k_zmp: Tuple[float, float]     #: K_zmp while walking, 0 < k < omega [1/s]
    walking_k_com: Tuple[float, float]     #: K_com while walking, k > omega [1/s]
    standing_k_zmp: Tuple[float, float]    #: K_zmp while standing, 0 < k < omega [1/s]
    standing_k_com: Tuple[float, float]    #: K_com while standing, k > omega [1/s]
    gain_transition_duration: float        #: min-jerk blend time between the sets [s]; 0 = step
    slow_walking_k_zmp: Tuple[float, float]  #: K_zmp while walking at planned speed <= v_lo [1/s]
    k_zmp_speed_range: Tuple[float, float]   #: (v_lo, v_hi): walking_k_zmp from v_hi on [m/s]
    k_zmp_speed_window: float              #: planned speed: mean DCM reference speeds over this [s]
    k_zmp_rate_limits: Tuple[float, float]   #: (rise, fall) of the scheduled K_zmp [1/s per s]

    def __post_init__(self):
        validate_zmp_com(self)

    @property
    def omega(self) -> float:
        return lipm_omega(self.com_height, self.gravity)


def validate_zmp_com(c: ZmpComConfig) -> None:
    if not (np.isfinite(c.dt) and c.dt > 0):
        raise ValueError('dt must be > 0, got %r' % (c.dt,))
    w = lipm_omega(c.com_height, c.gravity)
    for name in ('walking_k_zmp', 'standing_k_zmp', 'slow_walking_k_zmp'):
        k = as_vec2(name, getattr(c, name))
        if np.any(k <= 0.0) or np.any(k >= w):
            raise ValueError('%s must satisfy 0 < %s < omega = %.4f (eq. (13)), got %s'
                             % (name, name, w, k))
    for name in ('walking_k_com', 'standing_k_com'):
        k = as_vec2(name, getattr(c, name))
        if np.any(k <= w):
            raise ValueError('%s must satisfy %s > omega = %.4f (eq. (13)), got %s'
                             % (name, name, w, k))
    if not (np.isfinite(c.gain_transition_duration) and c.gain_transition_duration >= 0):
        raise ValueError('gain_transition_duration must be >= 0, got %r'
                         % (c.gain_transition_duration,))
    v = as_vec2('k_zmp_speed_range', c.k_zmp_speed_range)
    if not (v[0] >= 0.0 and v[1] > v[0]):
        raise ValueError('k_zmp_speed_range must be (v_lo, v_hi) with 0 <= v_lo < v_hi, got %s' % (v,))
    if not (np.isfinite(c.k_zmp_speed_window) and c.k_zmp_speed_window > 0):
        raise ValueError('k_zmp_speed_window must be > 0, got %r' % (c.k_zmp_speed_window,))
    rl = as_vec2('k_zmp_rate_limits', c.k_zmp_rate_limits)
    if not np.all(rl > 0):
        raise ValueError('k_zmp_rate_limits (rise, fall) must be > 0 [1/s per s], got %s' % (rl,))


def planned_speed(xi_ref: np.ndarray, k: int, dt: float, window: float) -> float:
    """The planned walking speed at sample k of the DCM reference xi_ref (M, 2): the highest mean
    speed |xi[j + n] - xi[j]| / (n dt), n = window / dt, over the stretches j >= k of the plan
    still ahead. With fewer than n samples left, the mean speed over what is left; 0 with fewer
    than two. Looking ahead, the gain is up before a start from standing; taking the highest,
    it stays up while a stop slows the robot down."""
    k = int(k)
    left = len(xi_ref) - 1 - k
    if left < 1:
        return 0.0
    xi = np.asarray(xi_ref, float)
    n = int(round(window / dt))
    if left <= n:
        return float(np.linalg.norm(xi[-1] - xi[k]) / (left * dt))
    d = xi[k + n:] - xi[k:len(xi) - n]
    return float(np.sqrt((d * d).sum(axis=1)).max() / (n * dt))


class SpeedScheduledKzmp:
    """The walking K_zmp of the speed schedule: target(v) from the planned speed, and the value in
    use, which moves towards the latest target by at most k_zmp_rate_limits per second.
    Per tick: set_speed(v) (optional), advance() -> K_zmp for this tick."""

    def __init__(self, c: ZmpComConfig):
        self._v_lo, self._v_hi = (float(x) for x in c.k_zmp_speed_range)
        self._k_slow = as_vec2('slow_walking_k_zmp', c.slow_walking_k_zmp)
        self._k_span = as_vec2('walking_k_zmp', c.walking_k_zmp) - self._k_slow
        self._rise, self._fall = (float(x) * c.dt for x in c.k_zmp_rate_limits)
        self.speed = 0.0
        self._target = self.target(0.0)
        self.value = self._target.copy()

    def target(self, v: float) -> np.ndarray:
        s = min(1.0, max(0.0, (float(v) - self._v_lo) / (self._v_hi - self._v_lo)))
        return self._k_slow + s * self._k_span

    def set_speed(self, v: float) -> None:
        """Planned walking speed [m/s] (non-finite: ignored, the last target stays)."""
        if np.isfinite(v):
            self.speed = float(v)
            self._target = self.target(v)

    def advance(self) -> np.ndarray:
        d = self._target - self.value
        if d.any():
            self.value = self.value + np.clip(d, -self._fall, self._rise)
        return self.value


@dataclass
class ZmpComOutput:
    x_star: np.ndarray       #: integrated CoM command x* (world, planar) [m], for t + dt
    xdot_star: np.ndarray    #: CoM velocity command xdot*, eq. (13) [m/s]
    k_zmp: np.ndarray        #: gains used this tick
    k_com: np.ndarray
    walking: bool            #: target gain set
    blend: float             #: min-jerk progress of the current transition, 1 = done


class GainSchedule:
    """Min-jerk blend between two gain sets (any arrays of equal shape), clocked by advance()."""

    def __init__(self, standing: np.ndarray, walking: np.ndarray, duration: float, dt: float,
                 walking_now: bool):
        self._sets = {False: np.asarray(standing, float), True: np.asarray(walking, float)}
        self.duration = float(duration)
        self.dt = float(dt)
        self.reset(walking_now)

    def set_walking_gains(self, walking: np.ndarray) -> None:
        """Change the walking set (a blend in progress goes on towards the new set; once done,
        the gains follow the set)."""
        self._sets[True] = np.asarray(walking, float)

    def reset(self, walking: bool) -> None:
        self.walking = bool(walking)
        self._from = self._sets[self.walking].copy()
        self._elapsed = self.duration
        self.value = self._from.copy()
        self.blend = 1.0

    def set_phase(self, walking: bool) -> None:
        """Start a transition if the phase changed (from the gains in use now)."""
        walking = bool(walking)
        if walking != self.walking:
            self._from = self.value.copy()
            self.walking = walking
            self._elapsed = 0.0

    def advance(self) -> np.ndarray:
        """Gains for this tick; then the transition clock moves on by dt."""
        target = self._sets[self.walking]
        if self.duration <= 0.0:
            s = 1.0
        else:
            s = min_jerk(self._elapsed / self.duration)[0]
        self.value = self._from + (target - self._from) * s
        self.blend = s
        self._elapsed = min(self._elapsed + self.dt, max(self.duration, 0.0))
        return self.value


class ZmpComController:
    """Eq. (13) with the gain schedule; x* integrated by forward Euler.

    Per tick: set_phase(walking) (optional), set_input(r_zmp_ref, r_zmp, x_ref, xdot_ref, x),
    advance(), output(). reset(x_star, walking) before the first tick (x* usually = measured CoM).
    """

    def __init__(self, config: ZmpComConfig):
        validate_zmp_com(config)
        self.config = config
        self.omega = config.omega
        standing = np.stack([as_vec2('standing_k_zmp', config.standing_k_zmp),
                             as_vec2('standing_k_com', config.standing_k_com)])
        walking = np.stack([as_vec2('walking_k_zmp', config.walking_k_zmp),
                            as_vec2('walking_k_com', config.walking_k_com)])
        self._k_com_walking = walking[1]
        self._k_zmp = SpeedScheduledKzmp(config)
        self._k_zmp_in_set = self._k_zmp.value       # the K_zmp in the schedule's walking set
        walking[0] = self._k_zmp_in_set
        self._schedule = GainSchedule(standing, walking, config.gain_transition_duration,
                                      config.dt, walking_now=False)
        self._x_star = None
        self._inp = None
        self._out = None

    def reset(self, x_star: np.ndarray, walking: bool) -> None:
        self._x_star = as_vec2('x_star', x_star)
        self._schedule.reset(walking)
        self._out = None

    def set_phase(self, walking: bool) -> None:
        self._schedule.set_phase(walking)

    def set_planned_speed(self, v: float) -> None:
        """Planned walking speed [m/s] for the walking K_zmp schedule (non-finite: ignored)."""
        self._k_zmp.set_speed(v)

    @property
    def planned_speed(self) -> float:
        return self._k_zmp.speed

    @property
    def walking(self) -> bool:
        return self._schedule.walking

    def set_input(self, r_zmp_ref, r_zmp, x_ref, xdot_ref, x) -> None:
        """Desired ZMP (DCM controller output), measured ZMP, CoM reference position/velocity,
        measured CoM; all planar, world frame."""
        self._inp = (as_vec2('r_zmp_ref', r_zmp_ref), as_vec2('r_zmp', r_zmp),
                     as_vec2('x_ref', x_ref), as_vec2('xdot_ref', xdot_ref), as_vec2('x', x))

    def advance(self) -> bool:
        if self._inp is None:
            raise RuntimeError('ZmpComController.advance() before set_input()')
        r_ref, r, x_ref, xd_ref, x = self._inp
        if self._x_star is None:
            self._x_star = x.copy()
        k_zmp_walking = self._k_zmp.advance()
        if k_zmp_walking is not self._k_zmp_in_set:      # it moved: the walking set follows
            self._k_zmp_in_set = k_zmp_walking
            self._schedule.set_walking_gains(np.stack([k_zmp_walking, self._k_com_walking]))
        k = self._schedule.advance()
        k_zmp, k_com = k[0], k[1]
        xdot_star = xd_ref - k_zmp * (r_ref - r) + k_com * (x_ref - x)
        self._x_star = self._x_star + xdot_star * self.config.dt
        self._out = ZmpComOutput(x_star=self._x_star.copy(), xdot_star=xdot_star,
                                 k_zmp=k_zmp.copy(), k_com=k_com.copy(),
                                 walking=self._schedule.walking, blend=self._schedule.blend)
        return True

    def output(self) -> ZmpComOutput:
        if self._out is None:
            raise RuntimeError('ZmpComController.output() before advance()')
        return self._out


class StableDcmModel:
    """CoM reference from the planned DCM through the stable CoM dynamics of (3):
    xdot = -omega (x - xi). Exact step with xi held over dt:
    x_{k+1} = xi + e^{-omega dt} (x_k - xi).

    set_input(xi_ref); advance(); output() -> (x_ref, xdot_ref) at the current tick, then the
    state moves on to the next tick.
    """

    def __init__(self, omega: float, dt: float):
        self.omega = float(omega)
        self.dt = float(dt)
        self._a = float(np.exp(-self.omega * self.dt))
        self._x = None
        self._xi = None
        self._out = None

    def reset(self, x: np.ndarray) -> None:
        self._x = as_vec2('x', x)
        self._out = None

    def set_input(self, xi_ref: np.ndarray) -> None:
        self._xi = as_vec2('xi_ref', xi_ref)

    def advance(self) -> bool:
        if self._xi is None:
            raise RuntimeError('StableDcmModel.advance() before set_input()')
        if self._x is None:
            self._x = self._xi.copy()
        x = self._x
        self._out = (x.copy(), self.omega * (self._xi - x))
        self._x = self._xi + self._a * (x - self._xi)
        return True

    def output(self):
        if self._out is None:
            raise RuntimeError('StableDcmModel.output() before advance()')
        return self._out
