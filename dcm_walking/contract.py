"""The topic contract (msgs_spec/contract.yaml), loaded once.

Nodes take topic names, types and QoS from here, so code and contract cannot drift.
"""
from __future__ import annotations

import functools
import os
from dataclasses import dataclass, field

import yaml


def _contract_path() -> str:
    here = os.path.dirname(os.path.abspath(__file__))
    candidates = [
        os.path.join(here, '..', 'msgs_spec', 'contract.yaml'),
    ]
    try:  # installed with colcon / pip data_files
        import sysconfig
        candidates.append(os.path.join(sysconfig.get_paths()['data'], 'share', 'dcm_walking',
                                       'msgs_spec', 'contract.yaml'))
    except Exception:  # pragma: no cover
        pass
    for c in candidates:
        if os.path.isfile(c):
            return os.path.normpath(c)
    raise FileNotFoundError('msgs_spec/contract.yaml not found (looked in: %s)' % candidates)


@dataclass(frozen=True)
class QosSpec:
    reliability: str
    durability: str
    history: str
    depth: int


@dataclass(frozen=True)
class TopicSpec:
    name: str
    type: str
    qos_profile: str
    qos: QosSpec
    publishers: tuple
    subscribers: tuple
    rate_hz: float
    fields: dict = field(default_factory=dict)


#: libyaml's SafeLoader where PyYAML has it (10x faster: each node process parses the contract and
#: its params files at start-up, beside five others on 2 cores), else the pure-Python one
SafeLoader = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)


#: libyaml's SafeDumper likewise (5x faster; the same text): the recorder rewrites the bag's
#: metadata.yaml at every topic it adds, about 25 times while the graph starts
SafeDumper = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)


def safe_load(stream):
    """yaml.safe_load with SafeLoader."""
    return yaml.load(stream, Loader=SafeLoader)


def safe_dump(data, stream=None, **kwargs):
    """yaml.safe_dump with SafeDumper."""
    return yaml.dump(data, stream, Dumper=SafeDumper, **kwargs)


@functools.lru_cache(maxsize=1)
def load() -> dict:
    """Return {topic_name: TopicSpec}."""
    with open(_contract_path()) as f:
        doc = safe_load(f)
    profiles = doc['qos_profiles']
    out = {}
    for name, t in doc['topics'].items():
        prof = dict(profiles[t['qos']])
        if 'depth' in t:
            prof['depth'] = int(t['depth'])
        out[name] = TopicSpec(name=name, type=t['type'], qos_profile=t['qos'], qos=QosSpec(**prof),
                              publishers=tuple(t.get('publishers', ())),
                              subscribers=tuple(t.get('subscribers', ())),
                              rate_hz=float(t.get('rate_hz', 0)), fields=t.get('fields') or {})
    return out


def topic(name: str) -> TopicSpec:
    """The contract entry of `name`; KeyError with a clear message if it is not in the contract."""
    c = load()
    if name not in c:
        raise KeyError('topic %r is not in msgs_spec/contract.yaml' % name)
    return c[name]


def reference_joint_names(topic_name: str) -> list:
    """joint_names of a MultiDOFJointTrajectory topic, as fixed in the contract."""
    return list(topic(topic_name).fields['joint_names'])
