"""The rclpy backend: a thin pass-through to a real ROS 2 Jazzy rclpy.

Adds only what the project needs on top of rclpy: QoS from the contract, `raw=` and
`publish_raw`, and the strict parameter policy (checked with our own parser on the same
arguments rclpy got, before rclpy's own checks). Not exercised in CI (no ROS 2 there).
"""
from __future__ import annotations

import sys

import rclpy
import rclpy.executors
import rclpy.node
import rclpy.qos
from rclpy.parameter import Parameter as _RclpyParameter

from ._common import QoSProfile, as_qos
from ._params import ParameterError, ParameterStore, ParameterType, RosArgs, _PT, parse_ros_args
from ._types import type_hash  # noqa: F401

_state = {'args': RosArgs()}

_PTYPE_TO_RCLPY = {
    ParameterType.BOOL: _RclpyParameter.Type.BOOL,
    ParameterType.INTEGER: _RclpyParameter.Type.INTEGER,
    ParameterType.DOUBLE: _RclpyParameter.Type.DOUBLE,
    ParameterType.STRING: _RclpyParameter.Type.STRING,
    ParameterType.BOOL_ARRAY: _RclpyParameter.Type.BOOL_ARRAY,
    ParameterType.INTEGER_ARRAY: _RclpyParameter.Type.INTEGER_ARRAY,
    ParameterType.DOUBLE_ARRAY: _RclpyParameter.Type.DOUBLE_ARRAY,
    ParameterType.STRING_ARRAY: _RclpyParameter.Type.STRING_ARRAY,
}


def init(args=None, context=None, domain_id=None):
    argv = list(sys.argv if args is None else args)
    _state['args'] = parse_ros_args(argv)  # our strict parse first (missing file -> ParameterError)
    rclpy.init(args=argv, context=context, domain_id=domain_id)


def shutdown(context=None):
    rclpy.shutdown(context=context)


def ok(context=None):
    return rclpy.ok(context=context)


def request_shutdown(context=None):
    """A clean stop asked from a signal handler: the context is shut down, spin() returns."""
    rclpy.try_shutdown(context=context)


def spin(node, executor=None):
    try:
        rclpy.spin(node, executor=executor)
    except rclpy.executors.ExternalShutdownException:
        pass


def spin_once(node, *, executor=None, timeout_sec=None):
    try:
        rclpy.spin_once(node, executor=executor, timeout_sec=timeout_sec)
    except rclpy.executors.ExternalShutdownException:
        pass


SingleThreadedExecutor = rclpy.executors.SingleThreadedExecutor


def to_rclpy_qos(qos) -> rclpy.qos.QoSProfile:
    q: QoSProfile = as_qos(qos)
    P = rclpy.qos
    return P.QoSProfile(
        history=(P.HistoryPolicy.KEEP_LAST if q.history == 'keep_last' else P.HistoryPolicy.KEEP_ALL),
        depth=q.depth,
        reliability=(P.ReliabilityPolicy.RELIABLE if q.reliability == 'reliable'
                     else P.ReliabilityPolicy.BEST_EFFORT),
        durability=(P.DurabilityPolicy.TRANSIENT_LOCAL if q.durability == 'transient_local'
                    else P.DurabilityPolicy.VOLATILE))


class Node(rclpy.node.Node):
    def __init__(self, node_name, *, cli_args=None, use_global_arguments=True,
                 parameter_overrides=None, **kw):
        super().__init__(node_name, cli_args=cli_args, use_global_arguments=use_global_arguments,
                         parameter_overrides=parameter_overrides, **kw)
        args = RosArgs()
        sources = ([_state['args']] if use_global_arguments else []) + \
                  ([parse_ros_args(['--ros-args'] + list(cli_args))] if cli_args else [])
        for a in sources:
            args.params_files += a.params_files
            args.loaded.update(a.loaded)
            args.overrides += a.overrides
        values = args.values_for(self.get_name(), self.get_namespace())
        for p in parameter_overrides or ():
            values[p.name] = (p.value, f'parameter_overrides of node {self.get_name()}')
        self._params = ParameterStore(self.get_name(), values, args.params_files)
        # rclpy declared use_sim_time itself; register it with our store (type + value check).
        self._params.declare('use_sim_time', False)

    def declare_parameter(self, name, value=None, descriptor=None, ignore_override=False):
        if '_params' not in self.__dict__:  # rclpy's own declarations during __init__
            return super().declare_parameter(name, value, descriptor, ignore_override) \
                if descriptor is not None else super().declare_parameter(name, value)
        desc = getattr(descriptor, 'description', '') if descriptor is not None else ''
        self._params.declare(name, value, desc)  # strict: raises ParameterError
        default = _PTYPE_TO_RCLPY[value] if isinstance(value, _PT) else value
        if descriptor is None:
            return super().declare_parameter(name, default)
        return super().declare_parameter(name, default, descriptor, ignore_override)

    def check_parameters_complete(self):
        self._params.check_complete()

    def create_publisher(self, msg_type, topic, qos_profile, **kw):
        pub = super().create_publisher(msg_type, topic, to_rclpy_qos(qos_profile), **kw)
        pub.publish_raw = pub.publish  # rclpy's publish() takes serialized bytes too
        return pub

    def create_subscription(self, msg_type, topic, callback, qos_profile, *, raw=False, **kw):
        return super().create_subscription(msg_type, topic, callback, to_rclpy_qos(qos_profile),
                                           raw=raw, **kw)


def get_message(type_name: str):
    from rosidl_runtime_py.utilities import get_message as _gm
    return _gm(type_name)


def serialize(msg) -> bytes:
    from rclpy.serialization import serialize_message
    return serialize_message(msg)


def deserialize(data, type_name: str):
    from rclpy.serialization import deserialize_message
    return deserialize_message(bytes(data), get_message(type_name))
