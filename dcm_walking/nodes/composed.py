"""Composed process: several of the graph's nodes in one process, on one EventsExecutor.

    python -m dcm_walking.nodes.composed NODE --ros-args ... -- NODE --ros-args ... --

Each NODE (planner, dcm_controller, wbc, sim_bridge) keeps its own name, parameters (its own
--ros-args block: params files and -p overrides, exactly as its own process would get), topics
and QoS: they still talk over topics, but Fast DDS delivers between them inside the process
and every callback runs on one thread, so a lockstep tick costs no inter-process wake-ups (a
JointState round trip: 0.24 ms in one process, 0.6-0.9 ms between two; docs/performance.md).
When sim_bridge is one of them its loop drives the process (its waits spin the shared
executor, so the controllers' callbacks run inside them); otherwise the process spins.

A configuration error of any node: one line naming it, exit 2, nothing run. An exception in any
node's callback ends the process with its traceback (the orchestrator then stops the graph).
"""
from __future__ import annotations

import faulthandler
import importlib
import sys

from dcm_walking.errors import ConfigError

# node name -> (module, class); construction order: the bridge last (its start barrier counts
# the other nodes' readers)
NODES = {'planner': ('dcm_walking.nodes.planner', 'PlannerNode'),
         'dcm_controller': ('dcm_walking.nodes.dcm_controller', 'DcmControllerNode'),
         'wbc': ('dcm_walking.nodes.wbc', 'WbcNode'),
         'sim_bridge': ('sim_bridge.node', 'SimBridge')}


def parse_groups(argv) -> dict:
    """{node: its ROS arguments ['--ros-args', ...]} from `NODE --ros-args ... -- NODE ...`.
    ValueError on an unknown or repeated node, or a node without a --ros-args block."""
    groups, i = {}, 0
    while i < len(argv):
        name = argv[i]
        if name not in NODES:
            raise ValueError('composed: unknown node %r (nodes: %s)' % (name, ', '.join(NODES)))
        if name in groups:
            raise ValueError('composed: node %s given twice' % name)
        if i + 1 >= len(argv) or argv[i + 1] != '--ros-args':
            raise ValueError('composed: node %s needs its --ros-args block' % name)
        j = i + 2
        while j < len(argv) and argv[j] != '--':
            j += 1
        groups[name] = argv[i + 1:j]
        i = j + 1
    if not groups:
        raise ValueError('composed: no node given')
    return groups


def main(argv=None) -> int:
    from dcm_walking import ros
    from dcm_walking.messages.common import freeze_startup_objects
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        groups = parse_groups(argv)
    except ValueError as e:
        print('error: %s' % e, file=sys.stderr)
        return 2
    faulthandler.enable()
    ros.install_stop_signals()
    ros.init(args=['composed'])
    objs = []
    try:
        ros.use_shared_executor()
        try:
            for name in NODES:
                if name not in groups:
                    continue
                ros.set_node_arguments(name, groups[name])
                module, cls = NODES[name]
                obj = getattr(importlib.import_module(module), cls)()
                ros.add_to_executor(obj.node)
                objs.append((name, obj))
        except ConfigError as e:
            print('error: %s' % e, file=sys.stderr)
            return 2
        freeze_startup_objects()
        try:
            driver = dict(objs).get('sim_bridge')
            if driver is not None:
                driver.run()
            else:
                ros.spin(objs[0][1].node)
        except KeyboardInterrupt:
            pass
        return 0
    finally:
        for _, obj in reversed(objs):
            close = getattr(obj, 'close', None)
            if close is not None:
                close()
        try:
            ros.shutdown()
        except Exception:  # noqa: BLE001 - already shutting down
            pass


if __name__ == '__main__':
    from dcm_walking.messages.common import exit_process
    exit_process(main())
