"""Reading bags, complete or cut short: raw CDR messages and a rosbags-typestore deserializer."""
from __future__ import annotations

import glob
import os
import warnings
from typing import Iterable, Iterator

from . import _meta
from .scan import scan


def mcap_files(bag_path: str | os.PathLike) -> list[str]:
    """The .mcap file(s) of a bag directory (per metadata.yaml if present), or [bag_path] for a file."""
    p = os.fspath(bag_path)
    if os.path.isfile(p):
        return [p]
    if not os.path.isdir(p):
        raise FileNotFoundError('no bag at %s' % p)
    info = _meta.read_metadata(p)
    files = []
    if info:
        for rel in info.get('relative_file_paths') or []:
            f = os.path.join(p, os.path.basename(rel))
            if os.path.isfile(f):
                files.append(f)
    if not files:
        files = sorted(glob.glob(os.path.join(p, '*.mcap')))
    if not files:
        raise FileNotFoundError('no .mcap file in bag directory %s' % p)
    return files


def _metadata_types(bag_path: str) -> dict:
    """{topic: type} from metadata.yaml (fallback when a channel's schema record was lost)."""
    if not os.path.isdir(bag_path):
        return {}
    info = _meta.read_metadata(bag_path) or {}
    out = {}
    for t in info.get('topics_with_message_count') or []:
        tm = t.get('topic_metadata') or {}
        if 'name' in tm and 'type' in tm:
            out[tm['name']] = tm['type']
    return out


def read_messages(bag_path: str | os.PathLike, topics: Iterable[str] | str | None = None
                  ) -> Iterator[tuple[str, str, int, bytes]]:
    """Yield (topic, type, log_time_ns, cdr_bytes) for every intact message, in file order.

    Works on complete bags and on bags cut short (SIGKILL, power cut): it reads sequentially,
    checks every chunk's CRC, skips damaged chunks and stops at the cut.  File order is the
    writer's arrival order (BagWriter writes in arrival order; sort by log_time if you need to).
    bag_path: bag directory or a single .mcap file.
    """
    bag_path = os.fspath(bag_path)
    if isinstance(topics, str):
        topics = [topics]
    wanted = set(topics) if topics is not None else None
    meta_types = _metadata_types(bag_path)
    for f in mcap_files(bag_path):
        res, unattributed = None, 0
        for kind, res, m in scan(f):
            if kind != 'message':
                continue
            cid, _seq, tlog, _tpub, data = m
            ch = res.channels.get(cid)
            if ch is None:
                unattributed += 1   # channel record lost with a damaged chunk: cannot attribute it
                continue
            if wanted is not None and ch.topic not in wanted:
                continue
            sc = res.schemas.get(ch.schema_id)
            msgtype = sc.name if sc is not None else meta_types.get(ch.topic, '')
            yield ch.topic, msgtype, tlog, data
        bad = getattr(res, 'bad_chunks', 0) if res is not None else 0
        if bad or unattributed:   # never drop messages silently
            warnings.warn('%s: %d damaged chunk(s) skipped, %d message(s) without a channel record '
                          'skipped (python -m dcm_walking.bag recover)' % (f, bad, unattributed),
                          RuntimeWarning, stacklevel=2)


def bag_schemas(bag_path: str | os.PathLike) -> dict:
    """{topic: (type, msgdef_text, offered_qos_profiles_yaml)} from the MCAP channel/schema records."""
    out = {}
    for f in mcap_files(bag_path):
        res = None
        for kind, r, _m in scan(f, with_messages=False):
            res = r
        for ch in res.channels.values():
            sc = res.schemas.get(ch.schema_id)
            if sc is None:
                continue
            out.setdefault(ch.topic, (sc.name, sc.data.decode('utf-8', 'replace'),
                                      dict(ch.metadata).get('offered_qos_profiles', '')))
    return out


class BagReader:
    """rosbags-typestore deserializer over read_messages().

    >>> with open_reader('run1') as r:
    ...     for topic, msgtype, t_ns, msg in r.messages(['/joint_states']):
    ...         print(t_ns, msg.position)
    """

    def __init__(self, bag_path: str | os.PathLike):
        self.path = os.fspath(bag_path)
        self._schemas = bag_schemas(self.path)
        self.topics = {k: v[0] for k, v in self._schemas.items()}
        for k, v in _metadata_types(self.path).items():
            self.topics.setdefault(k, v)
        ts = _meta.typestore()
        missing = {t: self._schemas[n][1] for n, t in self.topics.items()
                   if t not in ts.types and n in self._schemas}
        if missing:  # types unknown to Jazzy's typestore: register them from the bag's schemas
            from rosbags.typesys import Stores, get_types_from_msg, get_typestore
            ts = get_typestore(Stores.ROS2_JAZZY)
            add = {}
            for t, text in missing.items():
                add.update(get_types_from_msg(text, t))
            ts.register(add)
        self.typestore = ts

    def deserialize(self, cdr: bytes, msgtype: str):
        return self.typestore.deserialize_cdr(cdr, msgtype)

    def raw_messages(self, topics=None):
        return read_messages(self.path, topics)

    def messages(self, topics=None) -> Iterator[tuple[str, str, int, object]]:
        """Yield (topic, type, log_time_ns, deserialized message)."""
        for topic, msgtype, t, data in read_messages(self.path, topics):
            yield topic, msgtype, t, self.typestore.deserialize_cdr(data, msgtype)

    def __iter__(self):
        return self.messages()

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def open_reader(bag_path: str | os.PathLike) -> BagReader:
    """A BagReader (typestore-based deserializer) for a complete or truncated bag."""
    return BagReader(bag_path)
