"""Small helpers shared by the thin node wrappers (parameters, stamps, diagnostics, warnings)."""
from __future__ import annotations

import faulthandler
import sys

import numpy as np

from dcm_walking import contract
from dcm_walking.errors import ConfigError
from dcm_walking.messages.cdr_read import (NS, STAMP, U32, align, cdr_header_stamp_ns,  # noqa: F401 (re-exported)
                                           cdr_stamped_doubles)
from dcm_walking.ros import qos_from_contract
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue



class Params:
    """Typed access to a node's parameters: declare with a typed placeholder, read the value.

    The graph layer refuses a parameter that no params file or `-p` override sets (no silent
    defaults), and `done()` refuses keys in the files that the node did not declare.
    """

    def __init__(self, node):
        self.node = node

    def _get(self, name, placeholder):
        self.node.declare_parameter(name, placeholder)
        return self.node.get_parameter(name).value

    def float(self, name) -> float:
        return float(self._get(name, 0.0))

    def int(self, name) -> int:
        return int(self._get(name, 0))

    def str(self, name) -> str:
        return str(self._get(name, ''))

    def bool(self, name) -> bool:
        return bool(self._get(name, False))

    def floats(self, name) -> list:
        return [float(x) for x in self._get(name, [0.0])]

    def strs(self, name) -> list:
        return [str(x) for x in self._get(name, [''])]

    def choice(self, name, options) -> str:
        v = self.str(name)
        if v not in options:
            from dcm_walking.ros import ParameterError
            raise ParameterError('node %s: parameter %s = %r, expected one of %s'
                                 % (self.node.get_name(), name, v, ', '.join(options)))
        return v

    def done(self):
        self.node.check_parameters_complete()


def load_config(read_config, node):
    """read_config(Params(node)), with a ValueError raised while the configuration is built and
    validated (a gain outside the paper's bounds, arrays of different lengths) turned into a
    ConfigError naming the node. Errors after this point are not configuration errors."""
    try:
        return read_config(Params(node))
    except ConfigError:
        raise
    except ValueError as e:
        raise ConfigError('node %s: %s' % (node.get_name(), e)) from e


def read_posture(P: Params):
    """The standing posture shared by the bridge (initial state) and the wbc (walking posture)."""
    from dcm_walking.robot.icub import StandingPostureConfig
    seed_names = P.strs('posture.seed_joints')
    seed_values = P.floats('posture.seed_values')
    if len(seed_names) != len(seed_values):
        raise ValueError('posture.seed_joints and posture.seed_values differ in length')
    return StandingPostureConfig(com_height=P.float('posture.com_height'),
                                 foot_width=P.float('posture.foot_width'),
                                 com_x_offset=P.float('posture.com_x_offset'),
                                 torso_pitch=P.float('posture.torso_pitch'),
                                 s_seed=tuple(zip(seed_names, seed_values)))


def stamp_to_ns(stamp) -> int:
    return int(stamp.sec) * NS + int(stamp.nanosec)


def set_stamp(stamp, t_ns: int) -> None:
    stamp.sec = int(t_ns // NS)
    stamp.nanosec = int(t_ns % NS)


def pub(node, msg_type, topic: str):
    """Publisher on a contract topic, with the contract's QoS (type checked against the contract)."""
    spec = contract.topic(topic)
    _check_type(msg_type, spec)
    return node.create_publisher(msg_type, topic, qos_from_contract(topic))


def deep_qos(topic: str, min_depth: int):
    """The contract's QoS of `topic` (reliability, durability: matches every writer) with a reader
    history of at least `min_depth`: a reader that falls behind for a few ticks on a loaded
    machine must not lose reliable samples it needs."""
    from dcm_walking.ros import QoSProfile
    q = qos_from_contract(topic)
    return QoSProfile(depth=max(q.depth, int(min_depth)), reliability=q.reliability,
                      durability=q.durability, history=q.history)


def sub(node, msg_type, topic: str, callback, raw: bool = False, min_depth: int = 0):
    """Subscription on a contract topic with the contract's QoS (reader depth >= min_depth)."""
    spec = contract.topic(topic)
    _check_type(msg_type, spec)
    return node.create_subscription(msg_type, topic, callback, deep_qos(topic, min_depth), raw=raw)


def _check_type(msg_type, spec) -> None:
    from dcm_walking.ros import full_name
    if full_name(msg_type) != spec.type:
        raise TypeError('topic %s is %s in msgs_spec/contract.yaml, not %s'
                        % (spec.name, spec.type, full_name(msg_type)))


def wait_matched(node, publisher, n: int, timeout_s: float, topic: str) -> bool:
    """Block until `publisher` has at least n matched subscribers (DDS discovery runs in its own
    threads). Used once, before a node's first lockstep output, so that a volatile message of the
    first tick is not published before its reader exists."""
    import time
    from dcm_walking import ros
    t_end = time.monotonic() + timeout_s
    while publisher.get_subscription_count() < n:
        if not ros.ok():       # stop requested during start-up
            return False
        if time.monotonic() > t_end:
            node.get_logger().warn('%s: only %d of %d subscribers after %.1f s; going on'
                                   % (topic, publisher.get_subscription_count(), n, timeout_s))
            return False
        time.sleep(0.01)
    return True


class FirstWaitPublisher:
    """A publisher whose first publish() waits (once) until `n` subscribers have matched it, or
    `timeout_s` passed (wait_matched). A reader that has matched a writer does not mean the
    writer has matched the reader: DDS discovery completes on each side on its own, and a
    reliable volatile writer drops a message for a reader it does not know yet. So a first
    message that must be in the bag (tick 0's /walking/com_command, /joint_command, every node's
    first /diagnostics status) waits on the writer's side. n = 0: no wait."""

    def __init__(self, node, publisher, n: int, timeout_s: float, topic: str):
        if int(n) < 0:
            raise ValueError('%s: subscribers to wait for must be >= 0, got %r' % (topic, n))
        self.node, self.publisher, self.n, self.timeout_s, self.topic = (
            node, publisher, int(n), float(timeout_s), topic)
        self.matched = self.n == 0

    def publish(self, msg) -> None:
        if not self.matched:
            wait_matched(self.node, self.publisher, self.n, self.timeout_s, self.topic)
            self.matched = True
        self.publisher.publish(msg)

    def get_subscription_count(self) -> int:
        return self.publisher.get_subscription_count()


class Throttled:
    """Rate-limited warnings per reason key (sim-time independent: wall clock)."""

    def __init__(self, logger, period_s: float = 2.0):
        import time
        self._time = time.monotonic
        self.logger, self.period_s = logger, period_s
        self._last: dict = {}
        self.counts: dict = {}

    def warn(self, reason: str, key: str = None) -> None:
        key = key or reason.split(';')[0]
        self.counts[key] = self.counts.get(key, 0) + 1
        now = self._time()
        if now - self._last.get(key, -1e9) >= self.period_s:
            self._last[key] = now
            n = self.counts[key]
            self.logger.warn(reason + ('' if n == 1 else ' (%d times so far)' % n))


class StatusRate:
    """When a node publishes its /diagnostics status: every `every` ticks, on the ticks that carry
    the full statistics (every `full_every`), and at once on the tick where the level, the state
    or a watched value (a counter, a QP status) changes. So a fall, a fallback or a stale
    reference is in the bag on the tick it happens, and the last status always holds the final
    counts, while the ~2 deliveries per node and tick of a status nobody reads (0.6-0.8 ms of CPU
    per tick for the graph, docs/performance.md) are cut by `every`."""

    def __init__(self, every: int, full_every: int):
        if int(every) < 1 or int(full_every) < 1:
            raise ValueError('status_every_ticks and diagnostics_every_ticks must be >= 1, got %r and %r'
                             % (every, full_every))
        self.every, self.full_every = int(every), int(full_every)
        self._last = None

    def full(self, k: int) -> bool:
        """Whether tick k carries the stage statistics."""
        return k % self.full_every == 0

    def due(self, k: int, watched: tuple) -> bool:
        """Whether tick k publishes; `watched` holds the level, the state and the values whose
        change must be seen at once."""
        changed = watched != self._last
        self._last = watched
        return changed or k % self.every == 0 or self.full(k)


def diag_msg(name: str, t_ns: int, state: str, level: int, pairs) -> DiagnosticArray:
    arr = DiagnosticArray()
    set_stamp(arr.header.stamp, t_ns)
    st = DiagnosticStatus()
    st.level = bytes([level])
    st.name = name
    st.hardware_id = 'dcm_walking'
    st.message = state
    vals = [('state', state)] + list(pairs)
    kvs = []
    for k, v in vals:
        kv = KeyValue()
        kv.key, kv.value = str(k), str(v)
        kvs.append(kv)
    st.values = kvs
    arr.status = [st]
    return arr


def _cdr_string(out: bytearray, text: str) -> None:
    out.extend(b'\x00' * (align(len(out), 4) - len(out)))
    b = text.encode() + b'\x00'
    out.extend(U32.pack(len(b)))
    out.extend(b)


def diag_cdr(name: str, t_ns: int, state: str, level: int, pairs) -> bytes:
    """The CDR bytes of diag_msg(...) (DiagnosticArray, one status), written directly: 10-20 us
    against 170 us for building and converting the rosidl message, on every tick of every node.
    Byte-identical to rclpy's serialize_message of diag_msg (test/test_refs_cdr.py)."""
    out = bytearray(b'\x00\x01\x00\x00')
    out.extend(STAMP.pack(*divmod(int(t_ns), NS)))
    _cdr_string(out, '')                      # header.frame_id
    out.extend(b'\x00' * (align(len(out), 4) - len(out)))
    out.extend(U32.pack(1))                  # one status
    out.append(int(level))
    for text in (name, state, 'dcm_walking'):   # name, message, hardware_id
        _cdr_string(out, text)
    vals = [('state', state)] + list(pairs)
    out.extend(b'\x00' * (align(len(out), 4) - len(out)))
    out.extend(U32.pack(len(vals)))
    for k, v in vals:
        _cdr_string(out, str(k))
        _cdr_string(out, str(v))
    return bytes(out)


def vec(msg_vec3) -> np.ndarray:
    return np.array([msg_vec3.x, msg_vec3.y, msg_vec3.z])


def set_vec(dst, v) -> None:
    dst.x, dst.y, dst.z = float(v[0]), float(v[1]), float(v[2])


def set_quat_xyzw(dst, q) -> None:
    dst.x, dst.y, dst.z, dst.w = float(q[0]), float(q[1]), float(q[2]), float(q[3])


def quat_xyzw(q) -> np.ndarray:
    return np.array([q.x, q.y, q.z, q.w])


def freeze_startup_objects() -> None:
    """Move every object alive after a node's start-up (modules, models, the robot's pinocchio
    data: ~75 000 objects) out of the cyclic garbage collector's reach (gc.freeze). A full
    collection scanned them all: 27 ms, now and then on a control tick. The collections that
    remain scan only what was made since."""
    import gc
    gc.collect()
    gc.freeze()


def exit_process(code: int) -> None:
    """End a node's process with `code` once run_main returned: stdio flushed, then os._exit,
    without the interpreter's finalization. By then the node is closed (the recorder's bag
    finalized), its DDS entities destroyed and rclpy shut down (its logging flushed). The
    finalization that is skipped (module teardown and the middleware's static destructors) took
    130-190 ms per process, after the last atexit handler: a third of the graph's stop, which
    walk.py does in three groups one after the other (docs/performance.md)."""
    import logging
    import os
    logging.shutdown()
    for f in (sys.stdout, sys.stderr):
        try:
            f.flush()
        except (OSError, ValueError):   # closed or broken pipe: nothing more can be said there
            pass
    os._exit(code)


def run_main(make, run, args=None) -> int:
    """Standard node main: init the graph layer, `make()` the node (a ConfigError -- bad params
    file, unknown key, wrong type, gains outside the paper's bounds -- prints one line and
    returns 2, nothing started; any other exception is a bug and keeps its traceback), then `run(obj)` until Ctrl-C / SIGTERM (returns 0). `run` must
    return once ros.ok() is False (the signals only request the stop; they raise nothing). Any
    other exception propagates with its traceback (non-zero exit), so the orchestrator stops the
    graph.
    """
    from dcm_walking import ros
    faulthandler.enable()   # a crash in C code (MuJoCo, DDS, OSQP) leaves a Python traceback in the log
    ros.install_stop_signals()   # SIGTERM / Ctrl-C: ros.ok() turns False, run() returns
    try:
        ros.init(args=sys.argv if args is None else args)
    except ros.ParameterError as e:
        print('error: %s' % e, file=sys.stderr)
        return 2
    try:
        try:
            obj = make()
        except ConfigError as e:
            print('error: %s' % e, file=sys.stderr)
            return 2
        freeze_startup_objects()
        try:
            run(obj)
        except KeyboardInterrupt:
            pass
        finally:
            close = getattr(obj, 'close', None)
            if close is not None:
                close()
            node = getattr(obj, 'node', None)
            if node is not None:
                ros.destroy_node(node)
        return 0
    finally:
        try:
            ros.shutdown()
        except Exception:  # noqa: BLE001 - already shutting down
            pass
