"""The iCub model and a standing posture shared by the estimation and control tests (fixtures)."""
import pytest

from dcm_walking.robot import icub

#: leg joints bent so the standing posture is away from the knee singularity
SEED = (('l_hip_pitch', 0.5), ('r_hip_pitch', 0.5), ('l_knee', -1.0), ('r_knee', -1.0),
        ('l_ankle_pitch', -0.5), ('r_ankle_pitch', -0.5))


@pytest.fixture(scope='module')
def robot():
    return icub.IcubModel()


@pytest.fixture(scope='module')
def q0(robot):
    return icub.standing_posture(robot, icub.StandingPostureConfig(
        com_height=0.53, foot_width=0.14, com_x_offset=0.0, torso_pitch=0.1, s_seed=SEED))
