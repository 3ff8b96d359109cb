"""What rclpy lacks, without importing it: QoS profiles from the contract, and domain ids."""
from __future__ import annotations

import fcntl
import os
import random
import tempfile
import time
from dataclasses import dataclass

from dcm_walking import contract

__all__ = ['QoSProfile', 'qos_from_contract', 'qos_profile', 'PROFILES', 'pick_domain_id',
           'MAX_DOMAIN_ID', 'local_discovery_default', 'fast_acks_default', 'fast_discovery_default',
           'TOOLS_PROFILE', 'GRAPH_PROFILE', 'PROFILE_FILE_VARS']

_HERE = os.path.dirname(os.path.abspath(__file__))
#: Fast DDS profile of every process: participant announcements every 0.5 s (see the file)
GRAPH_PROFILE = os.path.join(_HERE, 'fastdds_graph.xml')
#: Fast DDS profile of the tools: GRAPH_PROFILE's participant, writers' heartbeat 20 ms
TOOLS_PROFILE = os.path.join(_HERE, 'fastdds_tools.xml')
#: the variables through which Fast DDS 2.x (Jazzy) and 3.x load an XML profile file
PROFILE_FILE_VARS = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')


def local_discovery_default(environ) -> None:
    """Jazzy's ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST in `environ` unless the user set a
    range: a run's graph stays on this host (walk.py, send_goal.py and replay.py agree on it).
    Export SUBNET to reach it from another machine."""
    environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')


def _user_profile(environ) -> bool:
    """A profile file is set that is not one of ours (a process that ran ros.init() has
    GRAPH_PROFILE in its environment, and so have its children)."""
    return any(environ.get(k) and environ[k] not in (GRAPH_PROFILE, TOOLS_PROFILE)
               for k in PROFILE_FILE_VARS)


def fast_discovery_default(environ) -> None:
    """Load GRAPH_PROFILE unless a profile file is set (the user's, or the tools' from
    fast_acks_default): processes started together find each other within ~0.5 s instead of at
    Fast DDS's next 3 s announcement. ros.init() calls it for every process of the graph."""
    if not any(environ.get(k) for k in PROFILE_FILE_VARS):
        environ[PROFILE_FILE_VARS[0]] = GRAPH_PROFILE


def fast_acks_default(environ) -> None:
    """Load TOOLS_PROFILE in this process unless the user set a profile file (GRAPH_PROFILE,
    inherited from a process that ran ros.init(), is replaced): `wait_acked` then
    returns ~20 ms after the readers have the message instead of at Fast DDS's next 3 s
    heartbeat. For tools that publish and wait (walk.py's goals, send_goal.py); call it after the
    graph's nodes got their environment (they do not need it) and before `init()`."""
    if not _user_profile(environ):
        for k in PROFILE_FILE_VARS[1:]:
            environ.pop(k, None)          # ours (GRAPH_PROFILE), replaced by the tools' one
        environ[PROFILE_FILE_VARS[0]] = TOOLS_PROFILE


# ------------------------------------------------------------------------------ QoS
@dataclass(frozen=True)
class QoSProfile:
    """The QoS of a ROS 2 endpoint, in ROS terms (what rclpy.qos.QoSProfile holds).

    reliability: 'reliable' | 'best_effort'; durability: 'volatile' | 'transient_local';
    history: 'keep_last' | 'keep_all'; depth: history depth."""
    depth: int = 10
    reliability: str = 'reliable'
    durability: str = 'volatile'
    history: str = 'keep_last'

    def __post_init__(self):
        if self.reliability not in ('reliable', 'best_effort'):
            raise ValueError(f'bad reliability {self.reliability!r}')
        if self.durability not in ('volatile', 'transient_local'):
            raise ValueError(f'bad durability {self.durability!r}')
        if self.history not in ('keep_last', 'keep_all'):
            raise ValueError(f'bad history {self.history!r}')
        if self.history == 'keep_last' and self.depth < 1:
            raise ValueError('keep_last needs depth >= 1')


def _profiles():
    with open(contract._contract_path()) as f:
        doc = contract.safe_load(f)
    return {k: QoSProfile(depth=int(v['depth']), reliability=v['reliability'],
                          durability=v['durability'], history=v['history'])
            for k, v in doc['qos_profiles'].items()}


PROFILES = _profiles()


def qos_profile(name: str, depth: int | None = None) -> QoSProfile:
    """A named profile of the contract (default, sensor_data, sensor_reliable, transient_local,
    clock), optionally with another depth."""
    p = PROFILES[name]
    if depth is not None:
        p = QoSProfile(depth=int(depth), reliability=p.reliability, durability=p.durability,
                       history=p.history)
    return p


def qos_from_contract(topic: str) -> QoSProfile:
    """The QoS that msgs_spec/contract.yaml gives `topic` (its profile and depth)."""
    q = contract.topic(topic).qos
    return QoSProfile(depth=q.depth, reliability=q.reliability, durability=q.durability,
                      history=q.history)


def as_qos(qos) -> QoSProfile:
    """Accept a QoSProfile, an int depth (rclpy shorthand: reliable volatile keep-last N),
    or a contract profile name."""
    if isinstance(qos, QoSProfile):
        return qos
    if isinstance(qos, bool):
        raise TypeError('qos must be a QoSProfile, a depth or a profile name')
    if isinstance(qos, int):
        return QoSProfile(depth=qos)
    if isinstance(qos, str):
        return qos_profile(qos)
    raise TypeError(f'qos must be a QoSProfile, a depth or a profile name, not {qos!r}')


# ------------------------------------------------------------------------------ domain ids
# The RTPS port mapping is 7400 + 250*domain + 2*participant_index + {0,1,10,11}; ports must
# stay < 65536, so domain ids above 232 fail. ROS 2 documents 0..101 (Linux ephemeral range
# starts at 32768 -> ids 102..232 may collide with ephemeral ports).
MAX_DOMAIN_ID = 232


_held_domains = {}   # domain id -> open lock file (held for the life of the process)


def domain_lock_dir() -> str:
    return os.environ.get('DCM_WALKING_DOMAIN_LOCK_DIR',
                          os.path.join(tempfile.gettempdir(), 'dcm_walking_domains'))


def pick_domain_id(seed=None) -> int:
    """A ROS_DOMAIN_ID in 1..200 for one run or test that no other process of this machine holds.

    Random (seeded from pid, time and urandom unless `seed` is given: not reproducible on
    purpose, it decides only which ports DDS uses), then reserved with an exclusive flock on
    <domain_lock_dir()>/domain_<id>.lock, held until this process exits. Two runs started at the
    same time used to meet on the same domain 1 time in 200 per pair and read each other's
    topics (a benchmark trial got another run's velocity goal). With `seed`, the id is
    returned as drawn, unreserved."""
    if seed is not None:
        return random.Random(seed).randint(1, 200)
    rng = random.Random((os.getpid() << 32) ^ time.time_ns() ^ int.from_bytes(os.urandom(4), 'little'))
    ids = list(range(1, 201))
    rng.shuffle(ids)
    lock_dir = domain_lock_dir()
    os.makedirs(lock_dir, exist_ok=True)
    for d in ids:
        if d in _held_domains:
            continue
        f = open(os.path.join(lock_dir, 'domain_%d.lock' % d), 'a+')
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        _held_domains[d] = f
        return d
    raise RuntimeError('no free ROS domain id in 1..200: all are held by dcm_walking processes '
                       '(lock files in %s)' % lock_dir)
