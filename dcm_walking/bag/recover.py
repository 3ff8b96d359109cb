"""Inspect and recover bags cut short (SIGKILL, power cut, full disk)."""
from __future__ import annotations

import os
import shutil
from dataclasses import asdict, dataclass, field

from . import _meta
from .reader import mcap_files
from .scan import scan


@dataclass
class RecoveryReport:
    bag_path: str
    out_path: str | None = None
    truncated: bool = False              # no MCAP footer (writer did not close) or garbage at the end
    messages_recovered: int = 0          # intact messages found (CRC-checked chunks)
    topics: dict = field(default_factory=dict)    # topic -> intact message count
    types: dict = field(default_factory=dict)     # topic -> message type
    first_time_ns: int | None = None
    last_time_ns: int | None = None
    bad_chunks: int = 0                  # complete chunks that failed CRC / decompression
    bytes_dropped: int = 0               # bytes not recovered (cut tail + bad chunks)
    file_size: int = 0
    chunks: int = 0
    unattributed_messages: int = 0       # messages whose channel record was lost
    stop_reason: str = ''
    metadata_state: str = ''             # custom_data 'dcm_walking.bag.state' of metadata.yaml
    files: list = field(default_factory=list)

    @property
    def duration_s(self) -> float:
        if self.first_time_ns is None or self.last_time_ns is None:
            return 0.0
        return (self.last_time_ns - self.first_time_ns) * 1e-9

    def to_dict(self) -> dict:
        d = asdict(self)
        d['duration_s'] = self.duration_s
        return d

    def __str__(self) -> str:
        return format_info(self)


def _analyze(bag_path: str, sink=None) -> tuple[RecoveryReport, dict]:
    """Scan every file of the bag; feed (topic, log, pub, data) to sink. Returns (report, channels)."""
    rep = RecoveryReport(bag_path=bag_path)
    info = _meta.read_metadata(bag_path) if os.path.isdir(bag_path) else None
    if info:
        rep.metadata_state = ((info.get('custom_data') or {}).get('dcm_walking.bag.state', ''))
    channels_by_topic: dict = {}
    for f in mcap_files(bag_path):
        rep.files.append(os.path.basename(f))
        res = None
        for kind, r, m in scan(f):
            res = r
            if kind != 'message':
                continue
            cid, _seq, tlog, tpub, data = m
            ch = r.channels.get(cid)
            if ch is None:
                rep.unattributed_messages += 1
                continue
            if ch.topic not in channels_by_topic:
                channels_by_topic[ch.topic] = (ch, r.schemas.get(ch.schema_id))
            rep.messages_recovered += 1
            rep.topics[ch.topic] = rep.topics.get(ch.topic, 0) + 1
            if rep.first_time_ns is None or tlog < rep.first_time_ns:
                rep.first_time_ns = tlog
            if rep.last_time_ns is None or tlog > rep.last_time_ns:
                rep.last_time_ns = tlog
            if sink is not None:
                sink(ch.topic, tlog, tpub, data)
        for ch in res.channels.values():
            channels_by_topic.setdefault(ch.topic, (ch, res.schemas.get(ch.schema_id)))
        rep.truncated = rep.truncated or res.truncated
        rep.bad_chunks += res.bad_chunks
        rep.bytes_dropped += res.bytes_dropped
        rep.file_size += res.file_size
        rep.chunks += res.chunks
        rep.stop_reason = rep.stop_reason or res.stop_reason
    for topic, (ch, sc) in channels_by_topic.items():
        rep.topics.setdefault(topic, 0)
        if sc is not None:
            rep.types[topic] = sc.name
    # Topics known only from metadata.yaml (their channel record was lost).
    for t in (info or {}).get('topics_with_message_count') or []:
        tm = t.get('topic_metadata') or {}
        if tm.get('name') and tm['name'] not in rep.types:
            rep.types[tm['name']] = tm.get('type', '')
            rep.topics.setdefault(tm['name'], 0)
    return rep, {'channels': channels_by_topic, 'metadata': info}


def inspect(bag_path: str | os.PathLike) -> RecoveryReport:
    """Read a bag (complete or not) without writing anything; CRC-check every chunk."""
    rep, _ = _analyze(os.fspath(bag_path))
    return rep


def recover(bag_path: str | os.PathLike, out_path: str | os.PathLike | None = None, *,
            overwrite: bool = False, compression: str = 'zstd') -> RecoveryReport:
    """Recover what is intact in `bag_path` into a complete, finalized bag.

    out_path defaults to '<bag>_recovered' next to the bag.  Keeps topics, types, message
    definitions and offered QoS (from the MCAP channel records, else metadata.yaml).  Messages
    keep their log/publish times and file order.  The input is never modified.
    """
    from .writer import BagWriter

    bag_path = os.path.abspath(os.fspath(bag_path))
    if out_path is None:
        base = bag_path[:-5] if bag_path.endswith('.mcap') else bag_path.rstrip(os.sep)
        out_path = base + '_recovered'
    out_path = os.path.abspath(os.fspath(out_path))
    if os.path.exists(out_path):
        if not overwrite:
            raise FileExistsError('%s exists; pass overwrite=True / --force' % out_path)
        shutil.rmtree(out_path)

    _, extra = _analyze(bag_path)  # pass 1: topics (channels may appear late in a file)
    w = BagWriter(out_path, background=False, flush_period_s=3600.0, compression=compression,
                  fsync=True, custom_data={'dcm_walking.bag.recovered_from': bag_path})
    try:
        meta_topics = {}
        for t in (extra['metadata'] or {}).get('topics_with_message_count') or []:
            tm = t.get('topic_metadata') or {}
            if tm.get('name'):
                meta_topics[tm['name']] = tm
        for topic, (ch, sc) in extra['channels'].items():
            md = dict(ch.metadata)
            qos = md.get('offered_qos_profiles')
            if not qos and topic in meta_topics:
                qos = meta_topics[topic].get('offered_qos_profiles')
            if sc is not None:
                w.add_topic(topic, sc.name, qos or None, msgdef=sc.data.decode('utf-8'),
                            type_hash=md.get('topic_type_hash') or
                            (meta_topics.get(topic) or {}).get('type_description_hash', ''))
            elif topic in meta_topics:
                w.add_topic(topic, meta_topics[topic]['type'], qos or None)
        for topic, tm in meta_topics.items():
            if topic not in w.topics:
                try:
                    w.add_topic(topic, tm['type'], tm.get('offered_qos_profiles') or None)
                except KeyError:
                    pass  # type unknown to the typestore and no schema in the file

        def sink(topic, tlog, tpub, data):
            if topic in w.topics:
                w.write(topic, data, tlog, tpub)

        rep, _ = _analyze(bag_path, sink)  # pass 2: copy
    finally:
        w.close()
    rep.out_path = out_path
    return rep


def _fmt_time(ns):
    if ns is None:
        return '-'
    import datetime
    dt = datetime.datetime.fromtimestamp(ns * 1e-9, tz=datetime.timezone.utc)
    return '%s (%d.%09d)' % (dt.strftime('%b %d %Y %H:%M:%S.%f')[:-3], ns // 10**9, ns % 10**9)


def _fmt_size(n):
    for unit in ('B', 'KiB', 'MiB', 'GiB'):
        if n < 1024 or unit == 'GiB':
            return ('%d %s' % (n, unit)) if unit == 'B' else ('%.1f %s' % (n, unit))
        n /= 1024.0


def format_info(rep: RecoveryReport) -> str:
    """`ros2 bag info`-like text."""
    lines = [
        'Files:             %s' % ', '.join(rep.files),
        'Bag size:          %s' % _fmt_size(rep.file_size),
        'Storage id:        mcap',
        'Duration:          %.3fs' % rep.duration_s,
        'Start:             %s' % _fmt_time(rep.first_time_ns),
        'End:               %s' % _fmt_time(rep.last_time_ns),
        'Messages:          %d' % rep.messages_recovered,
    ]
    width = max([len(t) for t in rep.topics] + [1])
    tw = max([len(rep.types.get(t, '')) for t in rep.topics] + [1])
    first = True
    for topic in sorted(rep.topics):
        lines.append('%s Topic: %-*s | Type: %-*s | Count: %d | Serialization Format: cdr' % (
            'Topic information:' if first else ' ' * 18, width, topic, tw,
            rep.types.get(topic, '?'), rep.topics[topic]))
        first = False
    if first:
        lines.append('Topic information:')
    if rep.truncated or rep.bad_chunks:
        why = []
        if rep.truncated:
            why.append('no footer: the writer did not close (%s)' % (rep.stop_reason or 'cut'))
        if rep.bad_chunks:
            why.append('%d chunk(s) failed CRC' % rep.bad_chunks)
        lines.append('Status:            TRUNCATED/DAMAGED -- %s; %d bytes unrecoverable; the '
                     'counts above are the intact messages. Run: python -m dcm_walking.bag recover '
                     '%s' % ('; '.join(why), rep.bytes_dropped, rep.bag_path))
    else:
        lines.append('Status:            complete (footer present, all %d chunk CRCs OK)' %
                     rep.chunks)
    if rep.unattributed_messages:
        lines.append('Unattributed:      %d messages (channel record lost)' %
                     rep.unattributed_messages)
    if rep.out_path:
        lines.append('Recovered to:      %s' % rep.out_path)
    return '\n'.join(lines)
