"""The step adjustment's tilt-corrected DCM (estimation/tilt_dcm.py): a robot turned rigidly about
its stance sole gives the true CoM displacement; the dead zone, the rate and the contact switch."""
import numpy as np
import pinocchio as pin
import pytest

from dcm_walking.estimation.tilt_dcm import TiltDcm, TiltDcmConfig, unseen_rotation

OMEGA = np.sqrt(9.81 / 0.52)
DT = 0.01
#: the flat estimate's base: iCub's root_link faces backwards (yaw pi), slightly pitched
R_FLAT = pin.utils.rpyToMatrix(0.01, -0.05, np.pi - 0.2)
P_STANCE = np.array([0.30, -0.07, 0.0])
P_COM = np.array([0.33, -0.01, 0.52])


def make(dead_zone=0.0, tau=0.03, enabled=True):
    return TiltDcm(TiltDcmConfig(enabled=enabled, dead_zone=dead_zone, rate_time_constant=tau, min_stance_share=0.8,
                                 dt=DT, omega=OMEGA))


def turned(axis_world, angle):
    """The IMU's base orientation and the true CoM of the robot turned about the stance sole."""
    R = pin.exp3(np.asarray(axis_world, float) * angle)
    return R @ R_FLAT, P_STANCE + R @ (P_COM - P_STANCE)


def step(t, R_imu, switches=0, xi=(0.35, 0.0)):
    t.set_input(R_imu, R_FLAT, P_COM, P_STANCE, switches, np.array(xi))
    t.advance()
    return t.output()


@pytest.mark.parametrize('axis', [(1, 0, 0), (0, 1, 0), (0.6, 0.8, 0)])
def test_a_rigid_turn_about_the_stance_sole_gives_the_true_com_displacement(axis):
    ang = np.radians(7.0)
    R_imu, p_true = turned(axis, ang)
    t = make(dead_zone=0.0)
    xi = np.array([0.35, 0.0])
    out = step(t, R_imu, xi=xi)                     # first tick: no rate yet
    # to 1 mm: the odometry's yaw is kept, and with the base pitched 3 deg a turn about a world
    # axis also moves the rpy yaw by ~ angle x pitch (0.3 mm at this lever)
    assert np.allclose(out - xi, (p_true - P_COM)[:2], atol=1e-3)
    assert np.linalg.norm(out - xi) > 0.05          # 7 deg at 0.52 m: ~6 cm
    # with a dead zone of 2 deg the robot is turned by 5 deg about the same axis
    t2 = make(dead_zone=np.radians(2.0))
    _, p5 = turned(axis, np.radians(5.0))
    assert np.allclose(step(t2, R_imu, xi=xi) - xi, (p5 - P_COM)[:2], atol=1e-3)
    assert np.linalg.norm((step(t2, R_imu, xi=xi) - xi) - (p_true - P_COM)[:2]) > 0.01


def test_a_tilt_the_odometry_sees_or_within_the_dead_zone_changes_nothing():
    xi = np.array([0.35, 0.0])
    t = make(dead_zone=np.radians(1.0))
    assert np.array_equal(step(t, R_FLAT, xi=xi), xi)                 # IMU agrees
    R_imu, _ = turned((1, 0, 0), np.radians(0.9))
    assert np.array_equal(step(t, R_imu, xi=xi), xi)                  # inside the dead zone
    # the odometry's yaw is kept: an IMU yaw that differs is not a tilt
    R_yaw = pin.utils.rpyToMatrix(0.0, 0.0, 0.3) @ R_FLAT
    assert np.allclose(step(make(), R_yaw, xi=xi), xi, atol=1e-12)
    off = make(enabled=False)
    R_imu, _ = turned((1, 0, 0), np.radians(7.0))
    assert np.array_equal(step(off, R_imu, xi=xi), xi)


def test_a_steady_tipping_rate_adds_its_com_velocity_over_omega():
    rate = 0.3            # [rad/s] about the world x axis (roll, as after a lateral push)
    t = make(dead_zone=0.0, tau=0.03)
    xi = np.array([0.35, 0.0])
    for k in range(60):   # 0.6 s, 20 time constants
        R_imu, p = turned((1, 0, 0), rate * k * DT)
        out = step(t, R_imu, xi=xi)
    v = (p - turned((1, 0, 0), rate * 58 * DT)[1])[:2] / DT     # the true CoM velocity
    assert abs(v[1]) > 0.1     # the rate term matters: 0.3 rad/s x 0.5 m
    assert np.allclose(out - xi, (p - P_COM)[:2] + v / OMEGA, atol=1e-3), (out - xi, v)


def test_a_contact_switch_holds_the_rate_instead_of_differentiating_the_jump():
    t = make(dead_zone=0.0, tau=0.0)
    R_imu, _ = turned((1, 0, 0), np.radians(5.0))
    step(t, R_imu, switches=0)
    step(t, R_imu, switches=0)
    assert np.allclose(t._rate, 0.0)
    # the new stance sole 14 cm to the side: dc changes by ~1.2 cm in one tick
    t.set_input(R_imu, R_FLAT, P_COM, P_STANCE + np.array([0.0, 0.14, 0.0]), 1, np.zeros(2))
    t.advance()
    assert np.allclose(t._rate, 0.0)          # not 1.2 m/s
    D = unseen_rotation(R_imu, R_FLAT, 0.0)
    assert np.allclose(t.output(), ((D - np.eye(3)) @ (P_COM - P_STANCE - [0, 0.14, 0]))[:2])


def test_no_correction_unless_the_stance_sole_carries_the_robot():
    """A turn about a sole that is not loaded (double support, a bounce, a chattering stance) is
    not the robot's: no correction, and the rate starts again from 0."""
    xi = np.array([0.35, 0.0])
    t = make(dead_zone=0.0, tau=0.0)
    for k in range(3):
        R_imu, _ = turned((1, 0, 0), 0.05 + 0.01 * k)
        t.set_input(R_imu, R_FLAT, P_COM, P_STANCE, 0, xi, 0.9)
        t.advance()
    assert np.linalg.norm(t.output() - xi) > 0.03 and np.linalg.norm(t._rate) > 0.1
    for share in (0.79, 0.5, float('nan')):
        t.set_input(R_imu, R_FLAT, P_COM, P_STANCE, 0, xi, share)
        t.advance()
        assert np.array_equal(t.output(), xi) and np.array_equal(t._rate, np.zeros(2)), share
    t.set_input(R_imu, R_FLAT, P_COM, P_STANCE, 0, xi, 1.0)
    t.advance()                     # loaded again: the turn, without a rate from before
    D = unseen_rotation(R_imu, R_FLAT, 0.0)
    assert np.allclose(t.output() - xi, ((D - np.eye(3)) @ (P_COM - P_STANCE))[:2])


@pytest.mark.parametrize('field,value', [('dead_zone', -0.1), ('dead_zone', 2.0), ('dead_zone', np.nan),
                                         ('rate_time_constant', -1.0), ('dt', 0.0), ('omega', np.inf),
                                         ('min_stance_share', 0.3), ('min_stance_share', 1.5),
                                         ('enabled', 1)])
def test_bad_configs_are_refused_naming_the_field(field, value):
    kw = dict(enabled=True, dead_zone=0.01, rate_time_constant=0.03, min_stance_share=0.8, dt=DT, omega=OMEGA)
    kw[field] = value
    with pytest.raises(ValueError, match=field.split('_')[0]):
        TiltDcmConfig(**kw)


def test_advance_before_input_and_output_before_advance_raise():
    t = make()
    with pytest.raises(RuntimeError):
        t.output()
    with pytest.raises(RuntimeError):
        t.advance()
