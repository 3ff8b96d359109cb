"""Graph introspection from the DDS built-in topics (DCPSParticipant / Publication / Subscription).

DDS backend only; the tests use it to check that our endpoints look like ROS 2 ones (``rt/``
topic names, ``pkg::msg::dds_::Name_`` types, ``typehash=RIHS01_...;`` and ``enclave=/;`` user
data). Call after dcm_walking.ros.init(); it uses the process's participant (so it also sees
this process's own endpoints).
"""
from __future__ import annotations

import time

from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsParticipant, \
    BuiltinTopicDcpsPublication, BuiltinTopicDcpsSubscription
from cyclonedds.core import Policy

from . import _dds

__all__ = ['discover']


def _user_data(qos) -> str:
    try:
        ud = qos[Policy.Userdata]
    except (KeyError, TypeError):
        return ''
    return ud.data.decode(errors='replace') if ud is not None else ''


def _policy_name(qos, cls):
    try:
        v = qos[cls]
    except (KeyError, TypeError):
        return None
    return type(v).__name__ if v is not None else None


def discover(timeout_sec: float = 1.0, settle_sec: float = 0.0) -> dict:
    """{'participants': [{key, user_data}], 'publications': [...], 'subscriptions': [...]}.

    Endpoints are {topic, type, user_data, participant, reliability, durability}."""
    p = _dds._ctx.participant()
    readers = {name: BuiltinDataReader(p, t) for name, t in (
        ('participants', BuiltinTopicDcpsParticipant), ('publications', BuiltinTopicDcpsPublication),
        ('subscriptions', BuiltinTopicDcpsSubscription))}
    out = {k: {} for k in readers}
    end = time.monotonic() + timeout_sec
    while True:
        for name, r in readers.items():
            for s in r.take(N=256):
                if not getattr(s, 'sample_info', None) or not s.sample_info.valid_data:
                    continue
                if name == 'participants':
                    out[name][str(s.key)] = {'key': str(s.key), 'user_data': _user_data(s.qos)}
                else:
                    out[name][str(s.key)] = {
                        'topic': s.topic_name, 'type': s.type_name, 'user_data': _user_data(s.qos),
                        'participant': str(s.participant_key),
                        'reliability': _policy_name(s.qos, Policy.Reliability),
                        'durability': _policy_name(s.qos, Policy.Durability)}
        if time.monotonic() >= end:
            break
        time.sleep(0.02)
    return {k: list(v.values()) for k, v in out.items()}
