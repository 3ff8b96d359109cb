"""The middleware layer: what rclpy lacks, on top of real rclpy (ROS 2 Jazzy, from the package index).

The only package of dcm_walking that imports rclpy (`test/test_ros_imports.py` enforces it);
nodes import message classes directly (``from sensor_msgs.msg import JointState``). What is here:

- ``Node``: an ``rclpy.node.Node`` with the project's strict parameter policy (no silent
  defaults, unknown keys refused, one error line naming file, node and key; see _params.py), QoS
  taken as contract profiles, and run-time parameter changes checked by the same validation as
  the file (``set_parameter_validator``).
- ``init`` / ``shutdown`` / ``ok`` / ``spin`` / ``spin_once`` / ``request_shutdown``: rclpy's,
  with ``ExternalShutdownException`` swallowed (a stop request ends spin() normally).
- ``qos_from_contract`` / ``qos_profile`` / ``pick_domain_id`` (_common.py).
See dcm_walking/ros/README.md.
"""
from __future__ import annotations

import importlib
import math
import os as _os
import sys as _sys
import time as _time

import rclpy
import rclpy.executors
import rclpy.node
import rclpy.qos
from rcl_interfaces.msg import SetParametersResult
from rclpy.parameter import Parameter as _RclpyParameter

from ._common import (MAX_DOMAIN_ID, PROFILES, QoSProfile, as_qos, fast_acks_default, fast_discovery_default,
                      local_discovery_default, pick_domain_id, qos_from_contract, qos_profile)
from ._params import (ParameterError, ParameterNotDeclaredError, ParameterStore, ParameterType,
                      RosArgs, check_value, parse_ros_args)

__all__ = ['init', 'shutdown', 'destroy_node', 'request_shutdown', 'ok', 'spin', 'spin_once', 'Node',
           'SingleThreadedExecutor', 'QoSProfile', 'qos_from_contract', 'qos_profile', 'PROFILES',
           'to_rclpy_qos', 'from_rclpy_qos', 'ParameterError', 'ParameterNotDeclaredError', 'ParameterType',
           'pick_domain_id', 'MAX_DOMAIN_ID', 'get_message', 'serialize', 'deserialize',
           'install_stop_signals', 'full_name', 'wait_acked', 'deserialize_message',
           'local_discovery_default', 'fast_acks_default', 'fast_discovery_default', 'take_all', 'polled']

_state = {'args': RosArgs(), 'stop': False}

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

SingleThreadedExecutor = rclpy.executors.SingleThreadedExecutor
from rclpy.experimental.events_executor import EventsExecutor  # noqa: E402


# ------------------------------------------------------------------------------ life cycle
_SLICE_S = 0.02   # longest wait inside spin(): how soon a stop request is seen when idle (0.1 s made
#                  each of walk.py's three stop groups wait 50 ms on average for its nodes to see it)


def init(args=None, domain_id=None) -> None:
    """rclpy.init, after the project's strict parse of the same arguments (a missing or malformed
    params file raises ParameterError naming it, before rcl's own less specific error).

    rclpy's signal handlers are off: install_stop_signals() puts ours in place, which only
    request the stop (request_shutdown). A stop requested before init holds.

    Fast DDS loads GRAPH_PROFILE (0.5 s participant announcements) unless a profile file is
    set: fast_discovery_default, before rcl creates the participant."""
    from rclpy.signals import SignalHandlerOptions
    fast_discovery_default(_os.environ)
    argv = list(_sys.argv if args is None else args)
    _state['args'] = parse_ros_args(argv)
    try:
        rclpy.init(args=argv, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as e:   # rcl's argument / params-file parser (RCLError is a RuntimeError)
        raise ParameterError('command line: rcl refused the ROS arguments: %s'
                             % ' '.join(str(e).split())) from None


def destroy_node(node) -> None:
    """Tear a node down while the interpreter is whole: its own executor shut down first (no
    event is then delivered to an entity being destroyed), then the node's DDS entities.
    Without it they went at the interpreter's exit, after rclpy's shutdown, and a planner
    process once died there with SIGSEGV (rclpy's EventsExecutor and entity destruction race:
    ros2/rclpy#1644). A shared executor (a composed process) is left to its owner."""
    ex = node.__dict__.get('_dw_executor')
    if ex is not None and ex is not _state.get('shared_executor'):
        ex.remove_node(node)
        ex.shutdown()
        node._dw_executor = None
    node.destroy_node()


def shutdown() -> None:
    """rclpy.try_shutdown; a pending stop request is cleared (a new init starts clean)."""
    rclpy.try_shutdown()
    _state['stop'] = False


def ok() -> bool:
    """False once a stop was requested, or when rclpy is not initialized / shut down."""
    return not _state['stop'] and rclpy.ok()


def request_shutdown() -> None:
    """A clean stop, safe in a signal handler: only a flag. ok() turns False; spin() returns
    within _SLICE_S; the node then closes and calls shutdown(). Nothing is raised in the node's
    code (no KeyboardInterrupt inside a bag write or a solver call)."""
    _state['stop'] = True


def _executor(node, executor):
    """`executor`, else the process's shared one (use_shared_executor: a composed process), else
    the node's own EventsExecutor (made once: rclpy.spin_once would add and remove the node on
    every call).

    rclpy's EventsExecutor (C++, rclpy.experimental, in Jazzy's rclpy 7.1) and not the
    SingleThreadedExecutor: the latter rebuilds its wait set in Python on every spin_once (every
    publisher's and subscription's QoS event handlers, six parameter services), which cost
    a quarter of each controller's CPU; a JointState round trip between two processes takes
    0.89 ms median with it against 1.64 ms (docs/performance.md)."""
    if executor is not None:
        return executor
    ex = node.__dict__.get('_dw_executor')
    if ex is None:
        ex = _state.get('shared_executor') or EventsExecutor(context=node.context)
        node._dw_executor = ex
        ex.add_node(node)
    return ex


def polled(_msg) -> None:
    """The callback of a subscription emptied by take_all on a node that is never spun (never
    called; rclpy needs a callable)."""


def take_all(subscription, limit: int = 100000) -> list:
    """Every message `subscription` holds now, as [(message, received_timestamp [ns, system
    clock]), ...] in arrival order, taken without an executor (its callback is not called).

    For the readers that need no low latency (the recorder, walk.py's monitor), on a node that is
    never spun: a batch every few tens of ms costs about 15 us per message, against 65-80 us through
    the EventsExecutor's one-callback-per-message path (docs/performance.md)."""
    out = []
    h = subscription.handle
    with h:
        for _ in range(limit):
            r = h.take_message(subscription.msg_type, subscription.raw)
            if r is None:
                break
            # an rmw without receive times gives 0: the time of the take, then
            out.append((r[0], r[1].get('received_timestamp') or _time.time_ns()))
    return out


def use_shared_executor() -> None:
    """Every node of this process spins one EventsExecutor (a composed process: a node's
    spin_once also runs the other nodes' callbacks). Call after init, before making nodes."""
    _state['shared_executor'] = EventsExecutor()


def deferrer(node):
    """A function defer(fn): in a composed process (one shared executor), fn runs after the
    callbacks that the current callback's publications started in this process (a steady-clock
    timer re-armed for 1 us: its event is queued behind the subscription events that a publish
    queued at once; the EventsExecutor has no guard conditions), in the order deferred; in a
    process of its own, at once. So a node can send its control-path output and leave the rest of
    its tick until the next node of the path has run."""
    if _state.get('shared_executor') is None:
        return lambda fn: fn()
    from rclpy.clock import Clock, ClockType
    pending = []

    def run():
        timer.cancel()
        while pending:
            pending.pop(0)()
    timer = node.create_timer(1e-6, run, clock=Clock(clock_type=ClockType.STEADY_TIME))
    timer.cancel()

    def defer(fn):
        pending.append(fn)
        timer.reset()
    return defer


def add_to_executor(node) -> None:
    """Attach `node` to its executor now (the shared one in a composed process), so its callbacks
    run when any node of the process spins."""
    _executor(node, None)


def set_node_arguments(node_name: str, cli_args) -> None:
    """ROS arguments of one node of this process (a composed process: each node has its own
    params files and -p overrides, as its own process would); Node(node_name) uses them instead
    of the process's global arguments."""
    _state.setdefault('node_args', {})[node_name] = list(cli_args)


def spin(node, executor=None) -> None:
    """rclpy's executor loop until ok() is False (stop request or shutdown)."""
    ex = _executor(node, executor)
    try:
        while ok():
            ex.spin_once(timeout_sec=_SLICE_S)
    except rclpy.executors.ExternalShutdownException:
        pass


def spin_once(node, *, executor=None, timeout_sec=None) -> None:
    """One callback, or none within min(timeout_sec, _SLICE_S) (callers loop on ok())."""
    t = _SLICE_S if timeout_sec is None else min(max(float(timeout_sec), 0.0), _SLICE_S)
    try:
        _executor(node, executor).spin_once(timeout_sec=t)
    except rclpy.executors.ExternalShutdownException:
        pass


def install_stop_signals() -> None:
    """SIGTERM and SIGINT (Ctrl-C) only request the stop (request_shutdown). A SIGINT ignored at
    start (a shell script's background job) stays ignored."""
    import signal as _signal

    def _on_signal(signum, frame):
        request_shutdown()
    _signal.signal(_signal.SIGTERM, _on_signal)
    if _signal.getsignal(_signal.SIGINT) is not _signal.SIG_IGN:
        _signal.signal(_signal.SIGINT, _on_signal)


def wait_acked(publisher, timeout_s: float) -> bool:
    """Block until every reliable subscriber acknowledged what `publisher` sent (False on timeout)."""
    from rclpy.duration import Duration
    return publisher.wait_for_all_acked(Duration(nanoseconds=int(timeout_s * 1e9)))


# ------------------------------------------------------------------------------ QoS
def to_rclpy_qos(qos) -> rclpy.qos.QoSProfile:
    """A contract QoSProfile (or a depth, or a contract profile name) as rclpy's QoSProfile."""
    P = rclpy.qos
    if isinstance(qos, P.QoSProfile):   # rclpy's own (e.g. the parameter-event publisher)
        return qos
    q: QoSProfile = as_qos(qos)
    return P.QoSProfile(
        history=(P.HistoryPolicy.KEEP_LAST if q.history == 'keep_last' else P.HistoryPolicy.KEEP_ALL),
        depth=q.depth,
        reliability=(P.ReliabilityPolicy.RELIABLE if q.reliability == 'reliable'
                     else P.ReliabilityPolicy.BEST_EFFORT),
        durability=(P.DurabilityPolicy.TRANSIENT_LOCAL if q.durability == 'transient_local'
                    else P.DurabilityPolicy.VOLATILE))


def from_rclpy_qos(q) -> QoSProfile:
    """rclpy's QoSProfile as the contract's QoSProfile (for comparisons with the contract)."""
    P = rclpy.qos
    return QoSProfile(depth=int(q.depth),
                      reliability='reliable' if q.reliability == P.ReliabilityPolicy.RELIABLE else 'best_effort',
                      durability=('transient_local' if q.durability == P.DurabilityPolicy.TRANSIENT_LOCAL
                                  else 'volatile'),
                      history='keep_last' if q.history == P.HistoryPolicy.KEEP_LAST else 'keep_all')


# ------------------------------------------------------------------------------ messages
def get_message(type_name: str):
    """'sensor_msgs/msg/JointState' -> the rosidl class (what rosidl_runtime_py's get_message
    does; that package is not on the index)."""
    try:
        pkg, kind, name = type_name.split('/')
    except ValueError:
        raise ValueError('message type %r: expected pkg/msg/Name' % type_name) from None
    try:
        return getattr(importlib.import_module('%s.%s' % (pkg, kind)), name)
    except (ImportError, AttributeError):
        raise ImportError('message type %s is not importable (package %s not installed?)'
                          % (type_name, pkg)) from None


def full_name(msg_type) -> str:
    """The 'pkg/msg/Name' of a rosidl message class."""
    pkg = msg_type.__module__.split('.')[0]
    return '%s/msg/%s' % (pkg, msg_type.__name__)


def serialize(msg) -> bytes:
    from rclpy.serialization import serialize_message
    return serialize_message(msg)


def deserialize(data, type_name: str):
    return deserialize_message(bytes(data), get_message(type_name))


def deserialize_message(data: bytes, msg_type):
    """rclpy.serialization.deserialize_message (the class given, not its name)."""
    from rclpy.serialization import deserialize_message as _d
    return _d(data, msg_type)


# ------------------------------------------------------------------------------ node
def _finite(v) -> bool:
    vals = v if isinstance(v, (list, tuple)) else [v]
    return all(not isinstance(x, float) or math.isfinite(x) for x in vals)


class Node(rclpy.node.Node):
    """rclpy Node with the strict parameter policy and run-time parameter validation.

    declare_parameter(name, placeholder): the placeholder (a value or a ParameterType) gives the
    TYPE only; the value must come from a params file or -p (ParameterError otherwise, naming
    node, key and files). check_parameters_complete() refuses keys the node never declared.
    Run-time changes (the parameter services): refused unless a validator is set
    (set_parameter_validator); declared type, finiteness and the validator all apply."""

    def __init__(self, node_name, *, cli_args=None, use_global_arguments=True,
                 parameter_overrides=None, **kw):
        own = _state.get('node_args', {}).get(node_name)
        if cli_args is None and own is not None:     # a node of a composed process
            cli_args, use_global_arguments = own, False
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
            values[p.name] = (p.value, 'parameter_overrides of node %s' % self.get_name())
        self._params = ParameterStore(self.get_name(), values, args.params_files)
        self._params.declare('use_sim_time', False)   # rclpy declared it itself
        self._validator = None
        self._declaring = False
        self.add_on_set_parameters_callback(self._on_set_parameters)

    def declare_parameter(self, name, value=None, descriptor=None, ignore_override=False):
        if '_params' not in self.__dict__:  # rclpy's own declarations during __init__
            return super().declare_parameter(name, value, descriptor, ignore_override) \
                if descriptor is not None else super().declare_parameter(name, value)
        desc = getattr(descriptor, 'description', '') if descriptor is not None else ''
        p = self._params.declare(name, value, desc)  # strict: raises ParameterError
        ptype = _PTYPE_TO_RCLPY[p.type_]
        self._declaring = True     # the value was checked above; on-set callbacks run here too
        try:
            if descriptor is None:
                return super().declare_parameter(name, ptype)
            return super().declare_parameter(name, ptype, descriptor, ignore_override)
        finally:
            self._declaring = False

    def check_parameters_complete(self) -> None:
        self._params.check_complete()

    def set_parameter_validator(self, validator) -> None:
        """validator({name: new value}) -> None to accept (and apply), or the refusal reason.
        It sees only well-typed, finite values of declared parameters."""
        self._validator = validator

    def _on_set_parameters(self, params):
        if '_params' not in self.__dict__ or self._declaring:
            return SetParametersResult(successful=True)
        changes = {}
        for p in params:
            if p.name == 'use_sim_time':
                return SetParametersResult(successful=False,
                                           reason='use_sim_time is fixed for the life of the node')
            try:
                decl = self._params.get(p.name)
            except ParameterNotDeclaredError:
                return SetParametersResult(successful=False, reason='%s: not a parameter of node %s'
                                           % (p.name, self.get_name()))
            value = p.value
            if hasattr(value, 'tolist'):      # array.array / numpy from the service request
                value = value.tolist()
            try:
                v = check_value(value, decl.type_)
            except TypeError as e:
                return SetParametersResult(successful=False, reason='%s: %s' % (p.name, e))
            if not _finite(v):
                return SetParametersResult(successful=False,
                                           reason='%s: non-finite value %r refused' % (p.name, v))
            changes[p.name] = v
        if self._validator is None:
            return SetParametersResult(successful=False, reason='node %s: parameters are read-only '
                                       'at run time (restart with another params file)'
                                       % self.get_name())
        reason = self._validator(changes)
        if reason:
            self.get_logger().warn('parameter change refused: %s' % reason)
            return SetParametersResult(successful=False, reason=reason)
        for name, v in changes.items():
            self._params.params[name].value = v
        self.get_logger().info('parameters changed at run time: %s'
                               % ', '.join('%s=%r' % kv for kv in changes.items()))
        return SetParametersResult(successful=True)

    def create_publisher(self, msg_type, topic, qos_profile, **kw):
        return super().create_publisher(msg_type, topic, to_rclpy_qos(qos_profile), **kw)

    def create_subscription(self, msg_type, topic, callback, qos_profile, *, raw=False, **kw):
        return super().create_subscription(msg_type, topic, callback, to_rclpy_qos(qos_profile),
                                           raw=raw, **kw)
