"""Configuration dataclasses of the trajectory optimization layer (paper Sec. III-A).

Every field is required (no silent defaults). ``PAPER_PRESET`` holds suggested values
matching the paper's own presets (walking-controllers, branch Humanoids2018, see
docs/design.md, "Paper presets"); the node fills the configs from the ROS params YAML and
``PlannerConfig.from_dict`` checks that nothing is missing or unknown.

Conventions
-----------
* step duration: time between two consecutive impacts (touch-downs), the decision variable
  of the unicycle planner; each step is a double support (``double_support_ratio`` of the
  duration) followed by the single support (swing) phase that ends with the impact.
* step length: forward component of the new footprint expressed in the stance foot frame
  (|dx| <= max_step_length); step width: lateral component (min <= |dy| <= max).
* sole frames: x forward, z up, under the ankle; the foot box spans
  x in [-foot_back, +foot_front], y in [-foot_width/2, +foot_width/2].
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

__all__ = [
    "FootGeometryConfig",
    "FootstepConfig",
    "DcmConfig",
    "SwingConfig",
    "PlannerConfig",
    "PAPER_PRESET",
]


def _finite(obj: Any, name: str) -> float:
    v = getattr(obj, name)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f"{type(obj).__name__}.{name} must be a finite number, got {v!r}")
    return float(v)


def _positive(obj: Any, name: str) -> float:
    v = _finite(obj, name)
    if v <= 0.0:
        raise ValueError(f"{type(obj).__name__}.{name} must be > 0, got {v!r}")
    return v


def _nonneg(obj: Any, name: str) -> float:
    v = _finite(obj, name)
    if v < 0.0:
        raise ValueError(f"{type(obj).__name__}.{name} must be >= 0, got {v!r}")
    return v


def _from_dict(cls, data: Mapping[str, Any], where: str):
    if not isinstance(data, Mapping):
        raise ValueError(f"{where}: expected a mapping, got {type(data).__name__}")
    names = [f.name for f in fields(cls)]
    missing = [n for n in names if n not in data]
    unknown = [k for k in data if k not in names]
    if missing:
        raise ValueError(f"{where}: missing required field(s) {missing}")
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {unknown}")
    return cls(**{n: data[n] for n in names})


@dataclass(frozen=True)
class FootGeometryConfig:
    """Foot sole rectangle in the sole frame (iCub: 19 x 9 cm, sole frame under the ankle)."""

    foot_front: float  # [m] box front edge x (0.126)
    foot_back: float  # [m] box back edge is at x = -foot_back (0.064)
    foot_width: float  # [m] box width along y (0.09)

    def __post_init__(self) -> None:
        _positive(self, "foot_front")
        _nonneg(self, "foot_back")
        _positive(self, "foot_width")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "FootGeometryConfig":
        return _from_dict(cls, data, "foot")


@dataclass(frozen=True)
class FootstepConfig:
    """Unicycle footstep planner constraints (after Dafarra et al. 2018)."""

    nominal_step_duration: float  # [s] preferred impact-to-impact time (0.85)
    min_step_duration: float  # [s] (0.75)
    max_step_duration: float  # [s] (0.95)
    double_support_ratio: float  # [-] double support / step duration, in (0, 1) (0.3)
    initial_double_support_duration: float  # [s] DS before the first step from standing (0.6)
    final_double_support_duration: float  # [s] DS after the closing step, DCM -> mid feet (0.8)
    max_step_length: float  # [m] |dx| of the new foot in the stance frame (0.20)
    nominal_step_width: float  # [m] wheel separation of the unicycle (0.16)
    min_step_width: float  # [m] (0.12)
    max_step_width: float  # [m] (0.22)
    max_yaw_change: float  # [rad] |yaw_new - yaw_stance| (0.31, i.e. ~18 deg)
    first_step_side: str  # "left" | "right" | "auto" (auto: turn side, else lateral side, else left)
    max_forward_speed: float  # [m/s] goal saturation (0.25)
    max_backward_speed: float  # [m/s] goal saturation, positive number (0.10)
    max_lateral_speed: float  # [m/s] goal saturation (0.05)
    max_yaw_rate: float  # [rad/s] goal saturation (0.35)
    duration_candidates: int  # [-] impact-time grid size over [min, max] (21)

    def __post_init__(self) -> None:
        for n in ("nominal_step_duration", "min_step_duration", "max_step_duration",
                  "initial_double_support_duration", "final_double_support_duration",
                  "max_step_length", "nominal_step_width", "min_step_width", "max_step_width",
                  "max_yaw_change"):
            _positive(self, n)
        for n in ("max_forward_speed", "max_backward_speed", "max_lateral_speed", "max_yaw_rate"):
            _nonneg(self, n)
        if not (self.min_step_duration <= self.nominal_step_duration <= self.max_step_duration):
            raise ValueError("FootstepConfig.nominal_step_duration must lie in "
                             "[min_step_duration, max_step_duration]")
        r = _finite(self, "double_support_ratio")
        if not 0.0 < r < 1.0:
            raise ValueError(f"FootstepConfig.double_support_ratio must be in (0, 1), got {r}")
        if not (self.min_step_width <= self.nominal_step_width <= self.max_step_width):
            raise ValueError("FootstepConfig.nominal_step_width must lie in "
                             "[min_step_width, max_step_width]")
        if self.max_yaw_change >= math.pi / 2:
            raise ValueError("FootstepConfig.max_yaw_change must be < pi/2")
        if self.first_step_side not in ("left", "right", "auto"):
            raise ValueError("FootstepConfig.first_step_side must be 'left', 'right' or 'auto', "
                             f"got {self.first_step_side!r}")
        if (isinstance(self.duration_candidates, bool) or not isinstance(self.duration_candidates, int)
                or self.duration_candidates < 2):
            raise ValueError("FootstepConfig.duration_candidates must be an int >= 2")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "FootstepConfig":
        return _from_dict(cls, data, "footsteps")


@dataclass(frozen=True)
class DcmConfig:
    """LIPM/DCM parameters, eq. (1)-(6)."""

    com_height: float  # [m] constant CoM height z0 above the ground (0.53)
    gravity: float  # [m/s^2] (9.81)
    zmp_offset_x: float  # [m] ZMP reference in the stance sole frame, x (0.031 = mid foot)
    zmp_offset_y: float  # [m] y for the left sole, mirrored (-y) for the right sole (0.0)

    def __post_init__(self) -> None:
        _positive(self, "com_height")
        _positive(self, "gravity")
        _finite(self, "zmp_offset_x")
        _finite(self, "zmp_offset_y")

    @property
    def omega(self) -> float:
        """omega = sqrt(g / z0), the LIPM natural frequency (Sec. II-C)."""
        return math.sqrt(self.gravity / self.com_height)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "DcmConfig":
        return _from_dict(cls, data, "dcm")


@dataclass(frozen=True)
class SwingConfig:
    """Swing foot and torso references (Sec. III-A, 'cubic spline interpolation')."""

    step_height: float  # [m] apex height of the swing sole (0.02)
    apex_time_ratio: float  # [-] apex time / swing duration, in (0, 1) (0.5)
    interpolation: str  # "cubic" (paper; C1) | "quintic" (minimum jerk, zero end accelerations)
    torso_pitch: float  # [rad] constant torso pitch reference (0.0)

    def __post_init__(self) -> None:
        _nonneg(self, "step_height")
        a = _finite(self, "apex_time_ratio")
        if not 0.0 < a < 1.0:
            raise ValueError(f"SwingConfig.apex_time_ratio must be in (0, 1), got {a}")
        if self.interpolation not in ("cubic", "quintic"):
            raise ValueError("SwingConfig.interpolation must be 'cubic' or 'quintic', "
                             f"got {self.interpolation!r}")
        _finite(self, "torso_pitch")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "SwingConfig":
        return _from_dict(cls, data, "swing")


@dataclass(frozen=True)
class PlannerConfig:
    """Whole trajectory optimization layer."""

    foot: FootGeometryConfig
    footsteps: FootstepConfig
    dcm: DcmConfig
    swing: SwingConfig
    horizon: float  # [s] the plan always covers walking up to t + horizon (2 s MPC + one step: 3.0)
    goal_pose_tolerance: float  # [m] goal-pose mode: stop when the unicycle is this close (0.02)
    goal_pose_speed: float  # [m/s] goal-pose mode: cruise speed (<= footsteps.max_forward_speed)
    goal_pose_yaw_rate: float  # [rad/s] goal-pose mode: largest turn rate (<= footsteps.max_yaw_rate)

    def __post_init__(self) -> None:
        for n, t in (("foot", FootGeometryConfig), ("footsteps", FootstepConfig),
                     ("dcm", DcmConfig), ("swing", SwingConfig)):
            if not isinstance(getattr(self, n), t):
                raise ValueError(f"PlannerConfig.{n} must be a {t.__name__}")
        _positive(self, "horizon")
        _positive(self, "goal_pose_tolerance")
        _positive(self, "goal_pose_speed")
        _positive(self, "goal_pose_yaw_rate")
        fs, ft = self.footsteps, self.foot
        if fs.min_step_width <= ft.foot_width:
            raise ValueError("FootstepConfig.min_step_width must exceed FootGeometryConfig.foot_width "
                             "(parallel feet would overlap)")
        if not (-ft.foot_back < self.dcm.zmp_offset_x < ft.foot_front
                and abs(self.dcm.zmp_offset_y) < ft.foot_width / 2):
            raise ValueError("DcmConfig.zmp_offset_x/zmp_offset_y must lie inside the foot box")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "PlannerConfig":
        if not isinstance(data, Mapping):
            raise ValueError("planner config: expected a mapping")
        names = [f.name for f in fields(cls)]
        missing = [n for n in names if n not in data]
        unknown = [k for k in data if k not in names]
        if missing:
            raise ValueError(f"planner: missing required field(s) {missing}")
        if unknown:
            raise ValueError(f"planner: unknown field(s) {unknown}")
        return cls(
            foot=FootGeometryConfig.from_dict(data["foot"]),
            footsteps=FootstepConfig.from_dict(data["footsteps"]),
            dcm=DcmConfig.from_dict(data["dcm"]),
            swing=SwingConfig.from_dict(data["swing"]),
            horizon=data["horizon"],
            goal_pose_tolerance=data["goal_pose_tolerance"],
            goal_pose_speed=data["goal_pose_speed"],
            goal_pose_yaw_rate=data["goal_pose_yaw_rate"],
        )

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


#: Suggested values (paper presets, docs/design.md, "Paper presets"). Use explicitly:
#: ``PlannerConfig.from_dict(PAPER_PRESET)``; nothing falls back to it silently.
PAPER_PRESET: dict = {
    "foot": {"foot_front": 0.126, "foot_back": 0.064, "foot_width": 0.09},
    "footsteps": {
        "nominal_step_duration": 0.85,
        "min_step_duration": 0.75,
        "max_step_duration": 0.95,
        "double_support_ratio": 0.3,
        "initial_double_support_duration": 0.6,
        "final_double_support_duration": 0.8,
        "max_step_length": 0.20,
        "nominal_step_width": 0.16,
        "min_step_width": 0.12,
        "max_step_width": 0.22,
        "max_yaw_change": 0.31,
        "first_step_side": "auto",
        "max_forward_speed": 0.25,
        "max_backward_speed": 0.10,
        "max_lateral_speed": 0.05,
        "max_yaw_rate": 0.35,
        "duration_candidates": 21,
    },
    "dcm": {"com_height": 0.53, "gravity": 9.81, "zmp_offset_x": 0.031, "zmp_offset_y": 0.0},
    "swing": {"step_height": 0.02, "apex_time_ratio": 0.5, "interpolation": "cubic", "torso_pitch": 0.0},
    "horizon": 3.0,
    "goal_pose_tolerance": 0.02,
    "goal_pose_speed": 0.25,
    "goal_pose_yaw_rate": 0.3,
}
