"""dcm_walking.planning: trajectory optimization layer (paper Sec. III-A).

Unicycle footstep planner, DCM reference (eq. (4)-(6) + double-support cubic), CoM/ZMP
references, swing-foot and torso references, online replanning. Pure Python + numpy.
"""
from .config import (PAPER_PRESET, DcmConfig, FootGeometryConfig, FootstepConfig, PlannerConfig,
                     SwingConfig)
from .dcm import DcmStep, PiecewiseDcm, dcm_eos_recursion, hermite_cubic
from .footsteps import Footstep, PoseGoal, UnicycleFootstepPlanner, UnicycleState, VelocityGoal
from .swing import FootTrajectory
from .walking_planner import InitialState, PlanSample, PlanState, SolePose, WalkingPlanner

__all__ = [
    "PAPER_PRESET", "DcmConfig", "FootGeometryConfig", "FootstepConfig", "PlannerConfig", "SwingConfig",
    "DcmStep", "PiecewiseDcm", "dcm_eos_recursion", "hermite_cubic",
    "Footstep", "PoseGoal", "UnicycleFootstepPlanner", "UnicycleState", "VelocityGoal",
    "FootTrajectory", "InitialState", "PlanSample", "PlanState", "SolePose", "WalkingPlanner",
]
