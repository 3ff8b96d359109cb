"""Parameters: rclpy typing, YAML files, -p overrides, /**, __node remap, and the strict rules."""
import subprocess
import sys
import textwrap

import pytest

from helpers_ros import subprocess_env

from dcm_walking import ros
from dcm_walking.ros import ParameterError, ParameterType


@pytest.fixture
def ctx(monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', str(ros.pick_domain_id()))
    started = []

    def start(*argv):
        ros.init(['prog', *argv])
        started.append(1)
    yield start
    if ros.ok():
        ros.shutdown()


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return str(p)


GOOD = """
    /**:
      ros__parameters:
        use_sim_time: true
    planner:
      ros__parameters:
        step_time: 0.85
        n_steps: 4
        mode: dcm
        enabled: true
        gains: [1.1, 0.042]
        names: [a, b]
        mpc:
          horizon: 2.0
          solver: {max_iter: 100}
    dcm_controller:
      ros__parameters:
        k_dcm: 1.1
"""


def declare_planner(n):
    n.declare_parameter('step_time', 0.0)
    n.declare_parameter('n_steps', 0)
    n.declare_parameter('mode', '')
    n.declare_parameter('enabled', False)
    n.declare_parameter('gains', [0.0])
    n.declare_parameter('names', ParameterType.STRING_ARRAY)
    n.declare_parameter('mpc.horizon', 0.0)
    n.declare_parameter('mpc.solver.max_iter', 0)


def test_good_file_override_and_wildcard(ctx, tmp_path):
    f = write(tmp_path, 'p.yaml', GOOD)
    ctx('--ros-args', '--params-file', f, '-p', 'planner:step_time:=0.9', '-p', 'planner:gains:=[2.0, 3.0]')
    n = ros.Node('planner')
    declare_planner(n)
    n.check_parameters_complete()
    assert n.get_parameter('step_time').value == 0.9  # -p wins over the file
    assert n.get_parameter('gains').value == [2.0, 3.0]
    assert n.get_parameter('n_steps').value == 4
    assert n.get_parameter('mode').value == 'dcm' and n.get_parameter('enabled').value is True
    assert n.get_parameter('names').value == ['a', 'b']
    assert n.get_parameter('mpc.solver.max_iter').value == 100  # nested dicts -> dotted names
    assert n.get_parameter('use_sim_time').value is True  # from /**
    assert n.get_clock().ros_time_is_active
    # /** applies to every node
    c = ros.Node('dcm_controller')
    c.declare_parameter('k_dcm', 0.0)
    c.check_parameters_complete()
    assert c.get_parameter('use_sim_time').value is True
    # rclpy itself holds the same values (its parameter services serve them)
    assert n.get_parameter('step_time').type_ == n.get_parameter('step_time').Type.DOUBLE
    assert {'step_time', 'mpc.horizon', 'use_sim_time'} <= set(n._parameters)


def test_unknown_key_refused(ctx, tmp_path):
    f = write(tmp_path, 'p.yaml', GOOD.replace('n_steps: 4', 'n_steps: 4\n        stpe_time: 1.0'))
    ctx('--ros-args', '--params-file', f)
    n = ros.Node('planner')
    declare_planner(n)
    with pytest.raises(ParameterError) as e:
        n.check_parameters_complete()
    msg = str(e.value)
    assert '\n' not in msg and f in msg and 'planner' in msg and 'stpe_time' in msg


def test_int_for_float_refused(ctx, tmp_path):
    f = write(tmp_path, 'p.yaml', GOOD.replace('step_time: 0.85', 'step_time: 1'))
    ctx('--ros-args', '--params-file', f)
    n = ros.Node('planner')
    with pytest.raises(ParameterError) as e:
        n.declare_parameter('step_time', 0.0)
    msg = str(e.value)
    assert '\n' not in msg and f in msg and 'planner' in msg and 'step_time' in msg and 'float' in msg


@pytest.mark.parametrize('bad', ['gains: [1, 0.042]', 'gains: 1.5', 'enabled: 1', 'n_steps: 4.0',
                                 'n_steps: true', 'mode: 3'])
def test_wrong_types_refused(ctx, tmp_path, bad):
    key = bad.split(':')[0]
    text = GOOD
    for line in ('gains: [1.1, 0.042]', 'enabled: true', 'n_steps: 4', 'mode: dcm'):
        if line.startswith(key + ':'):
            text = text.replace(line, bad)
    f = write(tmp_path, 'p.yaml', text)
    with pytest.raises(ParameterError) as e:    # at init (a list rcl cannot parse) or at declare
        ctx('--ros-args', '--params-file', f)
        declare_planner(ros.Node('planner'))
    assert key in str(e.value) and f in str(e.value) and '\n' not in str(e.value)


def test_missing_file_refused(ctx, tmp_path):
    missing = str(tmp_path / 'nope.yaml')
    with pytest.raises(ParameterError) as e:
        ctx('--ros-args', '--params-file', missing)
    assert missing in str(e.value) and '\n' not in str(e.value)


def test_missing_required_parameter_refused(ctx, tmp_path):
    f = write(tmp_path, 'p.yaml', GOOD)
    ctx('--ros-args', '--params-file', f)
    n = ros.Node('planner')
    with pytest.raises(ParameterError) as e:
        n.declare_parameter('swing_height', 0.02)
    msg = str(e.value)
    assert 'planner' in msg and 'swing_height' in msg and f in msg and '\n' not in msg
    # use_sim_time is the only parameter with a default
    m = ros.Node('other', use_global_arguments=False)
    assert m.get_parameter('use_sim_time').value is False


def test_remap_node_name_and_targeted_override(ctx, tmp_path):
    f = write(tmp_path, 'p.yaml', GOOD)
    ctx('--ros-args', '--params-file', f, '-r', '__node:=dcm_controller', '-p', 'dcm_controller:k_dcm:=2.5')
    n = ros.Node('whatever')
    assert n.get_name() == 'dcm_controller'
    assert n.declare_parameter('k_dcm', 0.0).value == 2.5
    n.check_parameters_complete()


def test_yaml_like_rcl(ctx, tmp_path):
    f = write(tmp_path, 'p.yaml', """
        n:
          ros__parameters:
            a: 1e3
            b: "1.0"
            c: [true, false]
        """)
    ctx('--ros-args', '--params-file', f, '-p', 'd:=-2')
    n = ros.Node('n')
    assert n.declare_parameter('a', 0.0).value == 1000.0  # rcl reads 1e3 as a double
    assert n.declare_parameter('b', '').value == '1.0'
    assert n.declare_parameter('c', [False]).value == [True, False]
    assert n.declare_parameter('d', 0).value == -2
    n.check_parameters_complete()


def test_main_exits_2_with_one_line(tmp_path):
    f = write(tmp_path, 'p.yaml', GOOD.replace('k_dcm: 1.1', 'k_dcm: 1'))
    code = textwrap.dedent("""
        import sys
        from dcm_walking import ros
        from dcm_walking.messages.common import run_main
        class C:
            def __init__(self):
                self.node = ros.Node('dcm_controller')
                self.node.declare_parameter('k_dcm', 0.0)
                self.node.check_parameters_complete()
        sys.exit(run_main(C, lambda c: ros.spin(c.node)))
        """)
    r = subprocess.run([sys.executable, '-c', code, '--ros-args', '--params-file', f],
                       env=subprocess_env(ros.pick_domain_id()), capture_output=True, text=True, timeout=30)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and f in lines[0] and 'dcm_controller' in lines[0] and 'k_dcm' in lines[0]


def test_config_errors_are_separate_from_value_errors(monkeypatch, capfd):
    """A ValueError while the configuration is built becomes a ConfigError naming the node
    (exit 2, one line); a ValueError anywhere else is a bug and keeps its traceback."""
    from dcm_walking import ros
    from dcm_walking.errors import ConfigError
    from dcm_walking.messages.common import load_config, run_main

    class FakeNode:
        def get_name(self):
            return 'wbc'

    def bad_gain(P):
        raise ValueError('kp must be > 1 on both axes, got [0.5 1.1]')

    with pytest.raises(ConfigError, match=r'^node wbc: kp must be > 1'):
        load_config(bad_gain, FakeNode())
    assert issubclass(ros.ParameterError, ConfigError)
    assert not issubclass(ConfigError, ValueError)

    for name in ('init', 'shutdown', 'install_stop_signals'):
        monkeypatch.setattr(ros, name, lambda *a, **k: None)

    def make_config_error():
        load_config(bad_gain, FakeNode())

    assert run_main(make_config_error, lambda o: None, args=[]) == 2
    assert "error: node wbc: kp must be > 1" in capfd.readouterr().err

    def make_bug():
        return int("not a number")   # a ValueError that is not a config error

    with pytest.raises(ValueError, match='invalid literal'):
        run_main(make_bug, lambda o: None, args=[])


def test_exit_process_flushes_stdio_and_logging_then_exits_with_the_code():
    """A node's process ends with os._exit after run_main (the interpreter's finalization took
    130-190 ms per process): what it printed, to pipes (block-buffered) and through logging,
    is still written, and the exit code is run_main's."""
    code = textwrap.dedent('''
        import logging, sys
        from dcm_walking.messages.common import exit_process
        logging.basicConfig(stream=sys.stdout, format='%(message)s')
        logging.getLogger('x').warning('a log record')
        print('then a line', end='')        # in the pipe's buffer until a flush
        sys.stderr.write('err line')
        exit_process(3)
        print('never')
    ''')
    env = subprocess_env(ros.pick_domain_id())
    env.pop('PYTHONUNBUFFERED', None)      # stdout to a pipe is then block-buffered, as for a node
    p = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True, timeout=60)
    assert p.returncode == 3, p.stderr
    assert p.stdout == 'a log record\nthen a line' and p.stderr == 'err line', (p.stdout, p.stderr)
