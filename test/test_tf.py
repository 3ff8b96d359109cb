"""/tf bytes: the numpy TfEncoder against rosbags' typestore (tf_message_cdr), and the link
poses against pinocchio's frame placements."""
import numpy as np
import pinocchio as pin
import pytest

from dcm_walking.messages.tf import TfEncoder, _typestore, tf_message_cdr
from dcm_walking.robot.icub import IcubModel


@pytest.mark.parametrize('names', [['a'], ['root_link', 'l_sole', 'chest'], ['ab', 'abc', 'abcd', 'x' * 9]])
@pytest.mark.parametrize('t_ns', [0, 1_230_000_000, 3_999_999_999_999])
def test_encoder_matches_typestore(names, t_ns):
    rng = np.random.default_rng(len(names))
    P = rng.normal(size=(len(names), 3))
    Q = rng.normal(size=(len(names), 4))
    Q /= np.linalg.norm(Q, axis=1, keepdims=True)
    fast = TfEncoder(names).encode(t_ns, P, Q)
    assert fast == tf_message_cdr(t_ns, list(zip(names, P, Q)))
    msg = _typestore().deserialize_cdr(fast, 'tf2_msgs/msg/TFMessage')
    assert [t.child_frame_id for t in msg.transforms] == names
    assert msg.transforms[-1].header.stamp.sec == t_ns // 10**9
    assert msg.transforms[-1].transform.rotation.w == Q[-1, 3]


def test_empty_message():
    assert TfEncoder([]).encode(0, np.zeros((0, 3)), np.zeros((0, 4))) == tf_message_cdr(0, [])


def test_body_poses_are_the_frame_placements():
    robot = IcubModel()
    q = pin.randomConfiguration(robot.model, -np.ones(robot.model.nq), np.ones(robot.model.nq))
    q[3:7] /= np.linalg.norm(q[3:7])
    P, Q = robot.body_poses(q)
    names = robot.body_names()
    assert len(names) == len(P) > 30
    pin.framesForwardKinematics(robot.model, robot.data, q)
    for i in (0, len(names) // 2, len(names) - 1):
        M = robot.data.oMf[robot.model.getFrameId(names[i])]
        np.testing.assert_allclose(P[i], M.translation, atol=1e-12)
        R = pin.Quaternion(Q[i, 3], Q[i, 0], Q[i, 1], Q[i, 2]).matrix()
        np.testing.assert_allclose(R, M.rotation, atol=1e-9)
