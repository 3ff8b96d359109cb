"""dcm_walking.wbc: whole-body QP inverse kinematics (paper Sec. III-C, eq. (14)-(19)).

No middleware here: numpy + pinocchio + osqp only.
"""
from .ik_tasks import (BaseDampingTask, BaseOrientationTask, ComTask, FootPoseTask, IkTask,
                       JointVelocityBounds, PostureTask, TaskRows, TorsoOrientationTask,
                       assemble_qp)
from .prepare import MinJerkJointInterpolator, PrepareRobotConfig, PrepareRobotOutput
from .qp_ik import HARD_TASKS, MODES, WbcConfig, WbcOutput, WbcReferences, WholeBodyIK
from .synthetic import SyntheticWalkConfig, SyntheticWalkingReference
from .tasks import TaskJacobians, TaskKinematics, rotation_angle, rotation_error, sk_vee

__all__ = ['MinJerkJointInterpolator', 'PrepareRobotConfig', 'PrepareRobotOutput', 'HARD_TASKS',
           'MODES', 'WbcConfig', 'WbcOutput', 'WbcReferences', 'WholeBodyIK',
           'SyntheticWalkConfig', 'SyntheticWalkingReference', 'TaskJacobians', 'TaskKinematics',
           'rotation_angle', 'rotation_error', 'sk_vee', 'BaseDampingTask', 'BaseOrientationTask',
           'ComTask', 'FootPoseTask', 'IkTask', 'JointVelocityBounds', 'PostureTask', 'TaskRows',
           'TorsoOrientationTask', 'assemble_qp']
