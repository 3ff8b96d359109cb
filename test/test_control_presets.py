"""Presets (dcm_walking.control.presets) are the params YAML, read as the dcm_controller node reads it."""
from __future__ import annotations

import dataclasses

import pytest

from dcm_walking.control import presets
from dcm_walking.errors import ConfigError
from dcm_walking.nodes.preflight import read_node_config


@pytest.mark.parametrize('variant', presets.VARIANTS)
def test_preset_is_the_node_config_of_the_same_files(variant):
    argv = ['--ros-args']
    for f in presets.params_files(variant):
        argv += ['--params-file', f]
    node = read_node_config('dcm_walking.nodes.dcm_controller', argv)['pipeline']
    assert presets.pipeline(variant) == node
    assert presets.pipeline(variant).dcm_controller == variant.split('_')[0]


def test_presets_follow_the_yaml_values():
    P = presets.YamlSection('dcm_controller', presets.params_files(presets.DEFAULT_VARIANT))
    pc = presets.pipeline()
    assert presets.COM_HEIGHT == P.float('com_height') == pc.com_height
    assert presets.zmp_com().walking_k_zmp == tuple(P.floats('zmp_com.walking_k_zmp'))
    assert pc.feedback_frame == P.str('feedback_frame')
    assert presets.estimator().filter_joint_velocities == P.bool('estimation.filter_joint_velocities')
    # lockstep (as in the files): the MPC has no wall-clock limit, as in the node
    assert P.bool('lockstep') and presets.mpc().time_limit == 0.0
    # overrides replace fields and are validated again
    assert presets.instantaneous(kp=(2.0, 2.0)).kp == (2.0, 2.0)
    with pytest.raises(ValueError):
        presets.instantaneous(kp=(0.5, 0.5))                     # eq. (7) needs K_p > 1
    assert dataclasses.replace(pc) == pc


def test_yaml_section_refuses_missing_keys_and_wrong_types(tmp_path):
    f = tmp_path / 'p.yaml'
    f.write_text('dcm_controller:\n  ros__parameters:\n    com_height: 1\n    gains: [1.0, 2]\n'
                 '    mode: fast\n')
    with pytest.raises(ConfigError, match='gains'):      # mixed list: refused as rcl does, at load
        presets.YamlSection('dcm_controller', [str(f)])
    f.write_text('dcm_controller:\n  ros__parameters:\n    com_height: 1\n    gains: 1.0\n'
                 '    mode: fast\n')
    P = presets.YamlSection('dcm_controller', [str(f)])
    with pytest.raises(ConfigError, match='com_height = 1, expected a double'):
        P.float('com_height')
    with pytest.raises(ConfigError, match='gains'):
        P.floats('gains')
    with pytest.raises(ConfigError, match='gravity is not set'):
        P.float('gravity')
    with pytest.raises(ConfigError, match='expected one of slow'):
        P.choice('mode', ('slow',))
    with pytest.raises(ConfigError, match='variant'):
        presets.params_files('instantaneous_torque')
