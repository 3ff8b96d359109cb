"""The recorder node's parameters (params/dcm_walking.yaml, section `recorder`) and the writers it
waits for at start-up; ROS-side, no rclpy node.

  bag_path (str)          output bag folder; must not exist yet
  topics (str[])          topics to record; ['*'] = every topic of msgs_spec/contract.yaml
  flush_period_s (float)  longest time a message waits in memory before it is on disk
  compression (str)       zstd | none (per chunk, readable by Foxglove)
  history_depth (int)     reader history per topic
  poll_period_s (float)   the readers are emptied in one batch this often (wall time)
  tf_period_s (float)     /tf written into the bag every this much sim time (from the states)
  robot_name (str)        URDF of the /tf links
  markers.*               /walking/markers: period_s, history_s, sample_period_s, line_width
  startup_wait.nodes (str[])    graph nodes whose writers the recorder matches before it records
  startup_wait.timeout_s (float) how long it waits for them (0: it does not wait)
"""
from __future__ import annotations

import math

from dcm_walking import contract
from dcm_walking.messages import markers
from dcm_walking.messages.common import Params
from dcm_walking.viz.markers import MarkersConfig

NODE_NAME = 'recorder'
TF_TOPICS = ('/tf', '/tf_static')
TF_SOURCES = {'/joint_states': 'js', '/ground_truth/odom': 'odom'}   # /tf is made from these
MADE_HERE = TF_TOPICS + (markers.TOPIC,)                                # not subscribed
GATE_TOPIC = '/joint_states'       # the bridge's start barrier counts its readers: subscribed last


def _needs(made: str, topics, sources) -> None:
    missing = [t for t in sources if t not in topics]
    if made in topics and missing:
        raise ValueError('recording %s needs %s recorded too (the recorder makes %s from them)'
                         % (made, ', '.join(missing), made))


def read_config(P: Params):
    bag_path = P.str('bag_path')
    topics = P.strs('topics')
    flush = P.float('flush_period_s')
    compression = P.choice('compression', ('zstd', 'none'))
    depth = P.int('history_depth')
    poll = P.float('poll_period_s')
    tf_period = P.float('tf_period_s')
    robot_name = P.str('robot_name')
    mk = MarkersConfig(period_s=P.float('markers.period_s'), history_s=P.float('markers.history_s'),
                       sample_period_s=P.float('markers.sample_period_s'),
                       line_width=P.float('markers.line_width'))
    wait_nodes = P.strs('startup_wait.nodes')
    wait_timeout = P.float('startup_wait.timeout_s')
    P.done()
    spec = contract.load()
    if topics == ['*']:
        topics = sorted(spec)
    unknown = [t for t in topics if t not in spec]
    if unknown:
        raise ValueError('topics not in msgs_spec/contract.yaml: %s' % ', '.join(unknown))
    if not bag_path:
        raise ValueError('parameter bag_path is empty')
    if not flush > 0:
        raise ValueError('flush_period_s must be > 0')
    if depth < 1:
        raise ValueError('history_depth must be >= 1, got %d' % depth)
    if not (0 < poll <= 0.5):
        raise ValueError('poll_period_s must be in (0, 0.5] s, got %r' % poll)
    if not tf_period > 0:
        raise ValueError('tf_period_s must be > 0, got %r' % tf_period)
    if not (wait_timeout >= 0 and math.isfinite(wait_timeout)):
        raise ValueError('startup_wait.timeout_s must be finite and >= 0, got %r' % wait_timeout)
    _needs('/tf', topics, TF_SOURCES)
    _needs(markers.TOPIC, topics, markers.SOURCES)
    return (bag_path, topics, flush, compression, depth, poll, tf_period, robot_name, mk,
            (wait_nodes, wait_timeout))


def expected_writers(spec, topics, nodes) -> dict:
    """{topic: number of writers to match before recording}: the contract's publishers of each
    recorded topic among `nodes` (topics made here and without such a publisher left out)."""
    out = {}
    for t in topics:
        n = sum(1 for p in spec[t].publishers if p in nodes)
        if t not in MADE_HERE and n:
            out[t] = n
    return out
