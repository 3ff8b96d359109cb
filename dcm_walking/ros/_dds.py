"""The Cyclone DDS backend: an rclpy-shaped API speaking ROS 2's wire conventions (DESIGN §4).

One DomainParticipant per process (as rmw_cyclonedds), shared by all nodes. Topics map to
``rt/<name>``, types to ``pkg::msg::dds_::Name_``, payloads are XCDR1, QoS is always explicit.
"""
from __future__ import annotations

import heapq
import itertools
import os
import sys
import threading
import time
from collections import deque

from cyclonedds.core import GuardCondition, InstanceState, Policy, Qos, ReadCondition, SampleState, \
    ViewState, WaitSet
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.internal import dds_infinity
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds._clayer import ddspy_take, ddspy_write

from . import _msggen
from ._common import Duration, Logger, QoSProfile, Time, as_qos, qos_profile
from ._params import ParameterError, ParameterStore, RosArgs, parse_ros_args, Parameter

__all__ = ['init', 'shutdown', 'request_shutdown', 'ok', 'spin', 'spin_once', 'Node', 'SingleThreadedExecutor',
           'loopback_config', 'dds_qos', 'ros_topic_to_dds']

_ANY = SampleState.Any | ViewState.Any | InstanceState.Any
_TAKE_N = 256

LOOPBACK_XML = (
    '<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any">'
    '<General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>'
    '<AllowMulticast>false</AllowMulticast></General>'
    '<Discovery><ParticipantIndex>auto</ParticipantIndex>'
    '<MaxAutoParticipantIndex>{max_index}</MaxAutoParticipantIndex>'
    '<Peers><Peer address="127.0.0.1"/></Peers></Discovery>'
    '</Domain></CycloneDDS>')


def loopback_config() -> str | None:
    """The Cyclone XML config used for this process, or None when Cyclone's own applies
    (a user CYCLONEDDS_URI, or DCM_WALKING_DDS_ALLOW_NETWORK=1)."""
    if os.environ.get('CYCLONEDDS_URI'):
        return None
    if os.environ.get('DCM_WALKING_DDS_ALLOW_NETWORK') == '1':
        return None
    return LOOPBACK_XML.format(max_index=int(os.environ.get('DCM_WALKING_DDS_MAX_PARTICIPANTS', '40')))


def domain_id() -> int:
    v = os.environ.get('ROS_DOMAIN_ID', '0').strip() or '0'
    d = int(v)
    if not 0 <= d <= 232:
        raise ValueError(f'ROS_DOMAIN_ID={d}: must be in 0..232 (Cyclone default port mapping)')
    return d


def dds_qos(q: QoSProfile, type_name: str, writer: bool) -> Qos:
    """Explicit DDS QoS for a ROS profile (DESIGN §4), with the typehash USER_DATA."""
    hist = Policy.History.KeepLast(q.depth) if q.history == 'keep_last' else Policy.History.KeepAll
    pol = [
        Policy.Reliability.Reliable(max_blocking_time=dds_infinity) if q.reliability == 'reliable'
        else Policy.Reliability.BestEffort,
        Policy.Durability.TransientLocal if q.durability == 'transient_local' else Policy.Durability.Volatile,
        hist,
        Policy.DataRepresentation(use_cdrv0_representation=True),
        Policy.Userdata(data=f'typehash={_msggen.type_hash(type_name)};'.encode()),
    ]
    if writer:
        pol.append(Policy.WriterDataLifecycle(autodispose=False))
        if q.durability == 'transient_local':
            pol.append(Policy.DurabilityService(cleanup_delay=0, history=hist, max_samples=-1,
                                                max_instances=-1, max_samples_per_instance=-1))
    return Qos(*pol)


def ros_topic_to_dds(topic: str) -> str:
    return 'rt' + topic


# ------------------------------------------------------------------------------ context
class _Context:
    def __init__(self):
        self.lock = threading.RLock()
        self.initialized = False
        self.is_shutdown = False
        self.stop_requested = False    # request_shutdown() (a signal handler): ok() is False
        self.args = RosArgs()
        self.argv = []
        self._domain = None
        self._participant = None
        self._topics = {}
        self.executors = set()
        self.default_executor = None

    def participant(self) -> DomainParticipant:
        with self.lock:
            if self._participant is None:
                did = domain_id()
                cfg = loopback_config()
                if cfg is not None:
                    self._domain = Domain(did, cfg)
                self._participant = DomainParticipant(did, qos=Qos(Policy.Userdata(data=b'enclave=/;')))
            return self._participant

    def topic(self, dds_name: str, cls) -> Topic:
        with self.lock:
            key = (dds_name, cls)
            t = self._topics.get(key)
            if t is None:
                t = Topic(self.participant(), dds_name, cls)
                self._topics[key] = t
            return t


_ctx = _Context()


def init(args=None, context=None, domain_id=None):
    """Initialise the process's ROS context; `args` as rclpy (default sys.argv)."""
    with _ctx.lock:
        if _ctx.initialized and not _ctx.is_shutdown:
            raise RuntimeError('dcm_walking.ros.init() called twice without shutdown()')
        if domain_id is not None:
            os.environ['ROS_DOMAIN_ID'] = str(int(domain_id))
        _ctx.argv = list(sys.argv if args is None else args)
        _ctx.args = parse_ros_args(_ctx.argv)
        _ctx.initialized = True
        _ctx.is_shutdown = False


def ok(context=None) -> bool:
    return _ctx.initialized and not _ctx.is_shutdown and not _ctx.stop_requested


def request_shutdown(context=None):
    """Ask for a clean stop, from a signal handler: ok() turns False and every executor wakes
    up, so spin() returns and the node's own code runs shutdown(). It never raises.

    A signal handler must not raise (KeyboardInterrupt) instead. Python runs handlers between
    bytecodes, even in Python code called from C. cyclonedds' take builds each SampleInfo by
    calling Python, and does not check for NULL: an exception raised there is a SIGSEGV
    (``Py_DECREF(NULL)`` in ``ddspy_take``). A request made before init() holds until
    shutdown()."""
    _ctx.stop_requested = True
    for ex in list(_ctx.executors):
        ex.wake()


def shutdown(context=None):
    with _ctx.lock:
        if not _ctx.initialized:
            return
        _ctx.is_shutdown = True
        for ex in list(_ctx.executors):
            ex.shutdown()
        _ctx.executors.clear()
        _ctx.default_executor = None
        _ctx._topics.clear()
        # Delete the participant and the domain in Cyclone now, not when the last Python object
        # that refers to them is collected: readers, writers and waitsets still held by node
        # objects would otherwise keep them (and Cyclone's receive threads) alive into the
        # interpreter's finalization, where a thread that is still receiving can crash the process
        # (SIGSEGV at exit; cyclonedds issue 1937). dds_delete of the participant deletes its
        # children and joins the domain's threads; the Python objects' own dds_delete later gets
        # a stale handle and does nothing.
        for ent in (_ctx._participant, _ctx._domain):
            if ent is not None:
                ent._delete(ent._ref)
        _ctx._participant = None
        _ctx._domain = None
        _ctx.initialized = False
        _ctx.stop_requested = False


def get_default_context():
    return _ctx


# ------------------------------------------------------------------------------ endpoints
class Publisher:
    def __init__(self, node, msg_type, topic, qos):
        self.node = node
        self.msg_type = msg_type
        self.type_name = _msggen.type_name_of(msg_type)
        self.topic_name = node._resolve_topic(topic)
        self.qos_profile = as_qos(qos)
        t = _ctx.topic(ros_topic_to_dds(self.topic_name), msg_type)
        self._writer = DataWriter(_ctx.participant(), t, qos=dds_qos(self.qos_profile, self.type_name, True))
        self._ref = self._writer._ref

    @property
    def topic(self):
        return self.topic_name

    def publish(self, msg):
        if type(msg) is not self.msg_type:
            raise TypeError(f'{self.topic_name}: expected {self.type_name}, got {type(msg).__name__}')
        self.publish_raw(msg.serialize(use_version_2=False))

    def publish_raw(self, data: bytes):
        """Write already serialized CDR (with its 4-byte header), e.g. from a bag."""
        n = len(data)
        if n % 4:
            data = bytes(data) + b'\0' * (4 - n % 4)
        ret = ddspy_write(self._ref, bytes(data))
        if ret < 0:
            raise RuntimeError(f'{self.topic_name}: DDS write failed ({ret})')

    def get_subscription_count(self) -> int:
        return _matched_count(self._writer.get_matched_subscriptions)

    def wait_for_acknowledgments(self, timeout_sec: float = 1.0) -> bool:
        return self._writer.wait_for_acks(int(timeout_sec * 1e9))

    def destroy(self):
        self.node._publishers.discard(self)
        self._writer = None


def _matched_count(get_matched) -> int:
    """len(get_matched()), retried when a match arrives during the call: cyclonedds-python sizes
    its buffer from a first count and then indexes it with the second (IndexError when the count
    grew in between; seen once at graph start-up in CI-like load)."""
    for _ in range(20):
        try:
            return len(get_matched())
        except IndexError:
            continue
    return len(get_matched())


class Subscription:
    def __init__(self, node, msg_type, topic, callback, qos, raw=False):
        self.node = node
        self.msg_type = msg_type
        self.type_name = _msggen.type_name_of(msg_type)
        self.topic_name = node._resolve_topic(topic)
        self.qos_profile = as_qos(qos)
        self.callback = callback
        self.raw = raw
        t = _ctx.topic(ros_topic_to_dds(self.topic_name), msg_type)
        self._reader = DataReader(_ctx.participant(), t, qos=dds_qos(self.qos_profile, self.type_name, False))
        self._ref = self._reader._ref
        self._cond = ReadCondition(self._reader, _ANY)

    @property
    def topic(self):
        return self.topic_name

    def get_publisher_count(self) -> int:
        return _matched_count(self._reader.get_matched_publications)

    def _take(self):
        """[(source_timestamp, raw bytes)] of the valid samples waiting."""
        ret = ddspy_take(self._ref, _ANY, _TAKE_N)
        if type(ret) is int:
            raise RuntimeError(f'{self.topic_name}: DDS take failed ({ret})')
        return [(info.source_timestamp, data) for data, info in ret if info.valid_data]

    def _deliver(self, data):
        if self.raw:
            self.callback(data)
        else:
            self.callback(self.msg_type.deserialize(data))

    def destroy(self):
        self.node._subscriptions.discard(self)
        self.node._graph_changed()
        self._cond = None
        self._reader = None


_timer_seq = itertools.count()


class Timer:
    def __init__(self, node, period_sec, callback, clock):
        self.node = node
        self._seq = next(_timer_seq)  # ties (same due time) run in creation order
        self.timer_period_ns = int(round(period_sec * 1e9))
        if self.timer_period_ns <= 0:
            raise ValueError('timer period must be > 0')
        self.callback = callback
        self.clock = clock
        self._canceled = False
        self.next_call_ns = None
        self.reset()

    def reset(self):
        self._canceled = False
        now = self.clock.now().nanoseconds
        # Under sim time before the first /clock, the timer starts at the first clock received.
        self.next_call_ns = None if (self.clock.ros_time_is_active and not self.clock._valid) \
            else now + self.timer_period_ns

    def cancel(self):
        self._canceled = True

    def is_canceled(self):
        return self._canceled

    def time_until_next_call(self):
        if self._canceled or self.next_call_ns is None:
            return None
        return self.next_call_ns - self.clock.now().nanoseconds

    def destroy(self):
        self._canceled = True
        self.node._timers.discard(self)


class Clock:
    """The node clock: wall time (time.time_ns) or, with use_sim_time, the last /clock."""

    def __init__(self, sim: bool):
        self.ros_time_is_active = sim
        self._sim_ns = 0
        self._valid = False

    @property
    def clock_type(self):
        return 'ROS_TIME' if self.ros_time_is_active else 'SYSTEM_TIME'

    def now(self) -> Time:
        if self.ros_time_is_active:
            return Time(nanoseconds=self._sim_ns)
        return Time(nanoseconds=time.time_ns())


# ------------------------------------------------------------------------------ node
class Node:
    """rclpy.node.Node-like. See dcm_walking/ros/README.md for the strict parameter rules."""

    def __init__(self, node_name, *, namespace=None, context=None, cli_args=None,
                 use_global_arguments=True, parameter_overrides=None, **_ignored):
        if not (_ctx.initialized and not _ctx.is_shutdown):   # a stop request still allows it
            raise RuntimeError('call dcm_walking.ros.init() before creating a Node')
        args = RosArgs()
        if use_global_arguments:
            g = _ctx.args
            args.params_files += g.params_files
            args.loaded.update(g.loaded)
            args.overrides += g.overrides
            args.node_name += g.node_name
            args.namespace = g.namespace
            args.log_level = g.log_level
        if cli_args:
            c = parse_ros_args(['--ros-args'] + list(cli_args) if '--ros-args' not in cli_args else cli_args)
            args.params_files += c.params_files
            args.loaded.update(c.loaded)
            args.overrides += c.overrides
            args.node_name += c.node_name
            args.namespace = c.namespace or args.namespace
        self._args = args
        self._name = args.resolved_name(node_name)
        ns = args.namespace or namespace or '/'
        self._namespace = ns if ns.startswith('/') else '/' + ns
        values = args.values_for(self._name, self._namespace)
        for p in (parameter_overrides.items() if isinstance(parameter_overrides, dict)
                  else ((p.name, p.value) for p in (parameter_overrides or ()))):
            values[p[0]] = (p[1], f'parameter_overrides of node {self._name}')
        self._params = ParameterStore(self._name, values, args.params_files)
        self._logger = Logger(self._name, args.log_level or 'info')
        self._publishers, self._subscriptions, self._timers = set(), set(), set()
        self._executor = None
        self._destroyed = False
        sim = self.declare_parameter('use_sim_time', False).value
        self._clock = Clock(sim)
        self._clock_sub = None
        if sim:
            from . import msg as _m
            self._clock_sub = self.create_subscription(_m.Clock, '/clock', self._on_clock,
                                                       qos_profile('clock'))
        _ctx.participant()

    # --- names
    def get_name(self):
        return self._name

    def get_namespace(self):
        return self._namespace

    def get_fully_qualified_name(self):
        return self._namespace.rstrip('/') + '/' + self._name

    def _resolve_topic(self, topic):
        if topic.startswith('/'):
            return topic
        if topic.startswith('~'):
            return self.get_fully_qualified_name() + topic[1:]
        return self._namespace.rstrip('/') + '/' + topic

    # --- endpoints
    def create_publisher(self, msg_type, topic, qos_profile, **_kw):
        p = Publisher(self, msg_type, topic, qos_profile)
        self._publishers.add(p)
        return p

    def create_subscription(self, msg_type, topic, callback, qos_profile, *, raw=False, **_kw):
        s = Subscription(self, msg_type, topic, callback, qos_profile, raw=raw)
        self._subscriptions.add(s)
        self._graph_changed()
        return s

    def create_timer(self, timer_period_sec, callback, callback_group=None, clock=None):
        t = Timer(self, timer_period_sec, callback, clock or self._clock)
        self._timers.add(t)
        self._graph_changed()
        return t

    def destroy_publisher(self, p):
        p.destroy()

    def destroy_subscription(self, s):
        s.destroy()

    def destroy_timer(self, t):
        t.destroy()

    @property
    def publishers(self):
        return list(self._publishers)

    @property
    def subscriptions(self):
        return list(self._subscriptions)

    def _graph_changed(self):
        if self._executor is not None:
            self._executor._dirty = True

    # --- clock
    def get_clock(self) -> Clock:
        return self._clock

    def _on_clock(self, msg):
        c = self._clock
        t = int(msg.clock.sec) * 1_000_000_000 + int(msg.clock.nanosec)
        back = c._valid and t < c._sim_ns
        c._sim_ns, c._valid = t, True
        fired = []
        for tm in self._timers:
            if tm._canceled or tm.clock is not c:
                continue
            if tm.next_call_ns is None or back:
                tm.next_call_ns = t + tm.timer_period_ns
                continue
            k = 0
            while tm.next_call_ns <= t:
                fired.append((tm.next_call_ns, tm._seq, tm))
                tm.next_call_ns += tm.timer_period_ns
                k += 1
                if k > 100000:  # a jump of more than 1e5 periods: resynchronise
                    tm.next_call_ns = t + tm.timer_period_ns
                    break
        if fired and self._executor is not None:
            fired.sort(key=lambda f: (f[0], f[1]))
            self._executor._push_front([f[2].callback for f in fired])
        elif fired:
            for f in fired:
                f[2].callback()

    # --- parameters
    def declare_parameter(self, name, value=None, descriptor=None, ignore_override=False):
        desc = ''
        if descriptor is not None:
            desc = getattr(descriptor, 'description', '') or (descriptor if isinstance(descriptor, str) else '')
        return self._params.declare(name, value, desc)

    def declare_parameters(self, namespace, parameters):
        out = []
        for item in parameters:
            name, value = item[0], item[1]
            desc = item[2] if len(item) > 2 else None
            out.append(self.declare_parameter(f'{namespace}.{name}' if namespace else name, value, desc))
        return out

    def get_parameter(self, name) -> Parameter:
        return self._params.get(name)

    def get_parameters(self, names):
        return [self._params.get(n) for n in names]

    def has_parameter(self, name):
        return name in self._params.params

    def check_parameters_complete(self):
        """Raise ParameterError if a params file / -p gives a key this node never declared."""
        self._params.check_complete()

    # --- misc
    def get_logger(self) -> Logger:
        return self._logger

    def destroy_node(self):
        if self._destroyed:
            return
        self._destroyed = True
        if self._executor is not None:
            self._executor.remove_node(self)
        for t in list(self._timers):
            t.destroy()
        for s in list(self._subscriptions):
            s.destroy()
        for p in list(self._publishers):
            p.destroy()


# ------------------------------------------------------------------------------ executor
class SingleThreadedExecutor:
    """Runs the callbacks of its nodes, one at a time, in arrival order.

    Messages are ordered by their DDS source timestamp across all readers (order within a reader
    is the writer's). A /clock message under sim time is followed immediately by the timer
    callbacks it makes due (one per period crossed, in time order), then the messages that arrived
    after it. Wall-time timers that are late skip missed periods (as rclpy)."""

    _SLICE = 0.1  # s: the longest uninterrupted wait (Ctrl-C is seen within this)

    def __init__(self, *, context=None):
        self._nodes = []
        self._queue = deque()
        self._dirty = True
        self._ws = None
        self._guard = None
        self._subs = []
        self._is_shutdown = False
        _ctx.executors.add(self)

    def add_node(self, node) -> bool:
        if node in self._nodes:
            return False
        if node._executor is not None and node._executor is not self:
            node._executor.remove_node(node)
        self._nodes.append(node)
        node._executor = self
        self._dirty = True
        return True

    def remove_node(self, node):
        if node in self._nodes:
            self._nodes.remove(node)
            node._executor = None
            self._dirty = True

    def get_nodes(self):
        return list(self._nodes)

    def shutdown(self, timeout_sec=None):
        self._is_shutdown = True
        if self._guard is not None:
            self._guard.set(True)
        return True

    def wake(self):
        if self._guard is not None:
            self._guard.set(True)

    def _rebuild(self):
        p = _ctx.participant()
        self._ws = WaitSet(p)
        self._guard = GuardCondition(p)
        self._ws.attach(self._guard)
        self._subs = [s for n in self._nodes for s in n._subscriptions]
        for s in self._subs:
            self._ws.attach(s._cond)
        self._dirty = False

    def _push_front(self, callbacks):
        self._queue.extendleft(reversed(callbacks))

    def _due_wall_timers(self):
        out = []
        for n in self._nodes:
            for t in n._timers:
                if t._canceled or t.clock.ros_time_is_active or t.next_call_ns is None:
                    continue
                now = time.time_ns()
                if t.next_call_ns <= now:
                    out.append((t.next_call_ns, t._seq, t))
                    missed = (now - t.next_call_ns) // t.timer_period_ns
                    t.next_call_ns += (missed + 1) * t.timer_period_ns
        out.sort(key=lambda f: (f[0], f[1]))
        return [f[2].callback for f in out]

    def _next_wall_deadline(self):
        d = None
        for n in self._nodes:
            for t in n._timers:
                if not t._canceled and not t.clock.ros_time_is_active and t.next_call_ns is not None:
                    d = t.next_call_ns if d is None else min(d, t.next_call_ns)
        return d

    def _collect(self):
        items = []
        for s in self._subs:
            if s._reader is None:
                continue
            for ts, data in s._take():
                items.append((ts, s, data))
        if len(items) > 1:
            items.sort(key=lambda x: x[0])  # stable: keeps per-reader order on equal stamps
        cbs = self._due_wall_timers()
        cbs.extend((lambda s=s, d=d: s._deliver(d)) for _, s, d in items)
        self._queue.extend(cbs)
        return bool(cbs)

    def spin_once(self, timeout_sec=None):
        """Run one ready callback, waiting up to timeout_sec (None = forever) for one."""
        if not self._queue:
            self._wait_for_work(timeout_sec)
        if self._queue:
            self._queue.popleft()()

    def _wait_for_work(self, timeout_sec):
        if self._dirty:
            self._rebuild()
        deadline = None if timeout_sec is None or timeout_sec < 0 else time.monotonic() + timeout_sec
        while True:
            if self._collect() or self._is_shutdown or not ok():
                return
            now = time.monotonic()
            if deadline is not None and now >= deadline:
                return
            wait = self._SLICE if deadline is None else min(self._SLICE, deadline - now)
            nd = self._next_wall_deadline()
            if nd is not None:
                wait = min(wait, max(0.0, (nd - time.time_ns()) / 1e9))
            if wait > 0:
                self._ws.wait(int(wait * 1e9))
                self._guard.take()
            if self._dirty:
                self._rebuild()

    def spin(self):
        while ok() and not self._is_shutdown:
            self.spin_once(self._SLICE)

    def spin_until(self, predicate, timeout_sec=None) -> bool:
        """Spin until predicate() is true (True) or timeout (False). Handy in tests."""
        end = None if timeout_sec is None else time.monotonic() + timeout_sec
        while not predicate():
            if not ok() or self._is_shutdown:
                return False
            rem = None if end is None else end - time.monotonic()
            if rem is not None and rem <= 0:
                return False
            self.spin_once(self._SLICE if rem is None else min(self._SLICE, rem))
        return True


def _default_executor():
    if _ctx.default_executor is None:
        _ctx.default_executor = SingleThreadedExecutor()
    return _ctx.default_executor


def spin_once(node, *, executor=None, timeout_sec=None):
    ex = executor or _default_executor()
    ex.add_node(node)
    ex.spin_once(timeout_sec)


def spin(node, executor=None):
    ex = executor or _default_executor()
    ex.add_node(node)
    ex.spin()
