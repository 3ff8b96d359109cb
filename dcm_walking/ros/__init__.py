"""The middleware layer: the ONLY package of dcm_walking that imports rclpy or cyclonedds.

An rclpy-shaped API with two backends, chosen at import time:
- ``rclpy`` when it is importable (a ROS 2 Jazzy install), a thin pass-through;
- ``dds`` otherwise: Cyclone DDS speaking ROS 2's wire conventions (DESIGN.md §4).
``DCM_WALKING_BACKEND=rclpy|dds`` forces either. See dcm_walking/ros/README.md.
"""
from __future__ import annotations

import os as _os
import sys as _sys

from ._common import (Duration, Logger, MAX_DOMAIN_ID, PROFILES, QoSProfile, Time, pick_domain_id,
                      qos_from_contract, qos_profile)
from ._params import ParameterError, ParameterNotDeclaredError, ParameterType, Parameter

__all__ = ['BACKEND', 'init', 'shutdown', 'request_shutdown', 'ok', 'spin', 'spin_once', 'SingleThreadedExecutor', 'Node',
           'QoSProfile', 'qos_from_contract', 'qos_profile', 'PROFILES', 'Time', 'Duration', 'Logger',
           'ParameterError', 'ParameterNotDeclaredError', 'ParameterType', 'Parameter',
           'pick_domain_id', 'MAX_DOMAIN_ID', 'get_message', 'serialize', 'deserialize', 'type_hash',
           'dump_declarations', 'declarations_markdown', 'run_node', 'install_stop_signals']


def _choose_backend() -> str:
    forced = _os.environ.get('DCM_WALKING_BACKEND', '').strip().lower()
    if forced in ('dds', 'cyclonedds'):
        return 'dds'
    if forced == 'rclpy':
        return 'rclpy'
    if forced:
        raise ImportError(f'DCM_WALKING_BACKEND={forced!r}: expected rclpy or dds')
    try:
        import rclpy  # noqa: F401
        return 'rclpy'
    except ImportError:
        return 'dds'


BACKEND = _choose_backend()

if BACKEND == 'rclpy':
    from ._rclpy import (Node, SingleThreadedExecutor, deserialize, get_message, init, ok,
                         request_shutdown, serialize, shutdown, spin, spin_once, type_hash)
else:
    from ._dds import Node, SingleThreadedExecutor, init, ok, request_shutdown, shutdown, spin, spin_once
    from ._msggen import deserialize, get_message, serialize, type_hash


def dump_declarations(node) -> list:
    """[{name, type, value, description, source}] of the parameters `node` declared."""
    from ._params import dump_declarations as _d
    return _d(node._params.params)


def declarations_markdown(node) -> str:
    """A markdown table of `node`'s declared parameters (for params/README.md)."""
    from ._params import declarations_markdown as _m
    return _m(node.get_name(), dump_declarations(node))


def install_stop_signals() -> None:
    """SIGTERM and SIGINT (Ctrl-C) ask for a clean stop with request_shutdown(): ok() turns False
    and spin() returns; nothing is raised in the middle of the node's code or of a middleware
    call (see _dds.request_shutdown). A SIGINT ignored at start (a shell script's background
    job) stays ignored."""
    import signal as _signal

    def _on_signal(signum, frame):
        request_shutdown()
    _signal.signal(_signal.SIGTERM, _on_signal)
    if _signal.getsignal(_signal.SIGINT) is not _signal.SIG_IGN:
        _signal.signal(_signal.SIGINT, _on_signal)


def run_node(make_node, args=None) -> int:
    """The standard main() of a dcm_walking node: init, make_node(), spin until Ctrl-C/SIGTERM
    (install_stop_signals) or shutdown.

    A ParameterError (bad params file, unknown key, wrong type, missing value) prints its one-line
    message to stderr and returns 2. Use as ``sys.exit(run_node(MyNode))``."""
    install_stop_signals()
    try:
        init(args=args)
    except ParameterError as e:
        print(f'error: {e}', file=_sys.stderr)
        return 2
    node = None
    try:
        node = make_node()
        spin(node)
    except ParameterError as e:
        print(f'error: {e}', file=_sys.stderr)
        return 2
    except KeyboardInterrupt:
        pass
    finally:
        if node is not None:
            try:
                node.destroy_node()
            except Exception:  # pragma: no cover
                pass
        shutdown()
    return 0
