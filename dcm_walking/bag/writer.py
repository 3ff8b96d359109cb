"""Crash-safe rosbag2 (MCAP storage, metadata v9) writer.

Layout written::

    path/
      metadata.yaml          provisional from open() on (rewritten at every add_topic), final at close()
      <name>_0.mcap          profile 'ros2', Schema+Channel records OUTSIDE chunks (readable from a
                             truncated file), then one CRC'd chunk (+ message indexes) at least every
                             flush_period_s or every chunk_size bytes, each followed by flush + fsync.

Threading / signal model:

* ``write()`` only appends a tuple to a deque (atomic under the GIL) and never takes a lock, so a
  Python signal handler that calls ``close()`` while the main thread is inside ``write()`` is safe.
* Chunks are built and written by a background daemon thread ("flusher") holding ``_lock``; Python
  signal handlers never run in that thread, so a chunk is never half-built when a handler fires.
* ``close()`` (idempotent) takes the lock, drains what is pending, writes the summary/footer and the
  final metadata.yaml.  If it is called from a signal handler that interrupted ``add_topic()`` in the
  same thread, it is deferred to the end of ``add_topic()``.

What a SIGKILL or power cut loses: the messages not yet in a closed chunk, i.e. at most about
``flush_period_s`` of data (chunks are closed when their oldest message is 0.9 flush_period_s old).
"""
from __future__ import annotations

import atexit
import collections
import os
import threading
import time
import weakref
from typing import Any

from mcap.writer import CompressionType, IndexType, Writer as _McapWriter

from . import _meta

_MSG_RECORD_OVERHEAD = 31  # opcode(1) + length(8) + channel(2) + seq(4) + log(8) + publish(8)


class BagWriterError(RuntimeError):
    pass


class _ChunkControlledWriter(_McapWriter):
    """mcap.Writer whose Schema/Channel records go outside chunks, straight to the data section.

    mcap's Writer puts them into the chunk being built, i.e. a file cut before that chunk is closed
    has no topic list at all.  Written before any chunk that uses them, they survive truncation and
    every sequential reader (mcap, mcap_ros2, @mcap/core, rosbags) sees them first.
    """

    _CB_ATTR = '_Writer__chunk_builder'  # mcap 1.x private attribute (pinned in requirements.lock)

    def _unchunked(self, fn, *args):
        self.flush()  # close the chunk in progress, if any (keeps record order valid)
        if not hasattr(self, self._CB_ATTR):  # pragma: no cover - future mcap: fall back to in-chunk
            return fn(*args)
        saved = getattr(self, self._CB_ATTR)
        setattr(self, self._CB_ATTR, None)
        try:
            rid = fn(*args)
            self.flush()  # chunk builder is None: writes the record builder to the stream
        finally:
            setattr(self, self._CB_ATTR, saved)
        return rid

    def register_schema(self, name, encoding, data):  # noqa: D102
        return self._unchunked(super().register_schema, name, encoding, data)

    def register_channel(self, topic, message_encoding, schema_id, metadata={}):  # noqa: B006,D102
        return self._unchunked(super().register_channel, topic, message_encoding, schema_id,
                               metadata)


def _close_at_exit(ref):
    w = ref()
    if w is not None:
        try:
            w.close()
        except Exception:  # pragma: no cover
            pass


class BagWriter:
    """Write a rosbag2 MCAP bag directory that survives SIGKILL / power cut (minus ~1 s tail).

    Args:
        path: bag directory to create (must not exist, or be an empty directory).
        chunk_size: close a chunk when its uncompressed size reaches this many bytes.
        flush_period_s: close a chunk (and fsync) at least this often while messages are pending.
        compression: 'zstd' (per chunk; Foxglove reads it), 'lz4' or 'none'.
        fsync: fsync the file after every chunk (power-cut safety). Disable only for benchmarks.
        background: build/flush chunks in a background thread (default). With False, write()
            flushes inline when a chunk is due (deterministic, for tests / offline rewriting).
        custom_data: extra string->string entries for metadata.yaml custom_data.
        metadata_period_s: while recording, rewrite the provisional metadata.yaml (counts so far,
            custom_data 'dcm_walking.bag.state: recording') at most this often, at a chunk flush.

    write() may be called from several threads (e.g. executor callbacks).
    """

    def __init__(self, path: str | os.PathLike, *, chunk_size: int = 1024 * 1024,
                 flush_period_s: float = 1.0, compression: str = 'zstd', fsync: bool = True,
                 background: bool = True, custom_data: dict | None = None,
                 metadata_period_s: float = 5.0):
        self.path = os.path.abspath(os.fspath(path))
        if os.path.exists(self.path):
            if not os.path.isdir(self.path) or os.listdir(self.path):
                raise BagWriterError('%s exists already (and is not an empty directory); '
                                     'not overwriting' % self.path)
        comp = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                'none': CompressionType.NONE, '': CompressionType.NONE,
                None: CompressionType.NONE}
        if compression not in comp:
            raise ValueError("compression must be 'zstd', 'lz4' or 'none', got %r" % (compression,))
        if flush_period_s <= 0:
            raise ValueError('flush_period_s must be > 0')
        self.chunk_size = int(chunk_size)
        self.flush_period_s = float(flush_period_s)
        self.compression = compression or 'none'
        self._fsync = bool(fsync)
        self._custom = {str(k): str(v) for k, v in (custom_data or {}).items()}

        os.makedirs(self.path, exist_ok=True)
        name = os.path.basename(self.path.rstrip(os.sep)) or 'bag'
        self.mcap_name = '%s_0.mcap' % name
        self.mcap_path = os.path.join(self.path, self.mcap_name)

        self._lock = threading.Lock()
        self._tls = threading.local()
        self._pending: collections.deque = collections.deque()
        self._pending_bytes_in = 0     # written by write() only
        self._pending_bytes_out = 0    # written by the flusher only
        self._oldest_pending_t = None  # monotonic time of the oldest message not yet flushed
        self._topics: dict[str, dict] = {}   # name -> {name,type,qos,hash,channel_id}
        self._by_channel: dict[int, str] = {}
        self._counts: dict[str, int] = {}
        self._seq: dict[int, int] = {}
        self._t_min = None
        self._t_max = None
        self._closed = False
        self._closing = False
        self._close_deferred = False
        self._error: BaseException | None = None
        self.chunks_written = 0
        self.bytes_written = 0
        self.metadata_period_s = float(metadata_period_s)
        self._last_meta_t = time.monotonic()

        self._file = open(self.mcap_path, 'wb')
        self._mcap = _ChunkControlledWriter(
            self._file, chunk_size=self.chunk_size, compression=comp[compression],
            index_types=IndexType.ALL, use_chunking=True, use_statistics=True,
            use_summary_offsets=True, repeat_channels=True, repeat_schemas=True,
            enable_crcs=True, enable_data_crcs=True)
        self._mcap.start(profile='ros2', library='dcm_walking.bag (mcap-python)')
        self._file.flush()
        self._sync()
        self._write_provisional_metadata()

        self._wake = threading.Event()
        self._stop = threading.Event()
        self._background = bool(background)
        self._thread = None
        if self._background:
            self._thread = threading.Thread(target=self._flusher, name='BagWriter-flusher',
                                            daemon=True)
            self._thread.start()
        atexit.register(_close_at_exit, weakref.ref(self))

    # ------------------------------------------------------------------ public API
    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def topics(self) -> dict:
        """{topic: type} of the registered topics."""
        return {k: v['type'] for k, v in self._topics.items()}

    def add_topic(self, name: str, type: str, qos_profile: Any = None, *,  # noqa: A002
                  msgdef: str | None = None, type_hash: str | None = None) -> int:
        """Register a topic; returns its MCAP channel id. Idempotent for the same (name, type).

        qos_profile: the publisher's OFFERED QoS: a contract profile dict
            ({reliability, durability, history, depth}), a dcm_walking.contract.QosSpec, a list of
            such (one per publisher), a full rosbag2 v9 QoS dict, or the YAML string of
            MCAP `offered_qos_profiles`.  None -> rosbag2 default (reliable, volatile, keep_last 10).
        msgdef / type_hash: override the definition taken from rosbags' ROS2_JAZZY typestore
            (needed only for types the typestore does not know).
        """
        if name in self._topics:
            if self._topics[name]['type'] != type:
                raise BagWriterError('topic %s already added with type %s' %
                                     (name, self._topics[name]['type']))
            return self._topics[name]['channel_id']
        if msgdef is None:
            msgdef, h = _meta.msgdef_for(type)
            type_hash = type_hash if type_hash is not None else h
        profiles = _meta.qos_profiles(qos_profile)
        self._enter()
        try:
            with self._lock:
                self._check_open()
                schema_id = self._mcap.register_schema(
                    name=type, encoding='ros2msg', data=msgdef.encode('utf-8'))
                cmeta = {'offered_qos_profiles': _meta.dump_qos_yaml(profiles)}
                if type_hash:
                    cmeta['topic_type_hash'] = type_hash
                cid = self._mcap.register_channel(topic=name, message_encoding='cdr',
                                                  schema_id=schema_id, metadata=cmeta)
                self._file.flush()
                self._sync()
                self._topics[name] = {'name': name, 'type': type, 'qos': profiles,
                                      'hash': type_hash or '', 'channel_id': cid}
                self._by_channel[cid] = name
                self._counts[name] = 0
                self._seq[cid] = 0
                self._write_provisional_metadata()
        finally:
            self._leave()
        return cid

    def write(self, topic: str, data: bytes | bytearray | memoryview, log_time_ns: int | None = None,
              publish_time_ns: int | None = None) -> None:
        """Queue one message: RAW CDR bytes (as received from DDS / typestore.serialize_cdr).

        log_time_ns: receive time (default: time.time_ns()); publish_time_ns defaults to it.
        Never blocks on I/O when background=True.
        """
        if self._closed:
            raise BagWriterError('bag %s is closed' % self.path)
        if self._error is not None:
            raise BagWriterError('background flush failed: %r' % (self._error,))
        t = self._topics.get(topic)
        if t is None:
            raise BagWriterError('topic %s not added (call add_topic first)' % topic)
        if log_time_ns is None:
            log_time_ns = time.time_ns()
        if publish_time_ns is None:
            publish_time_ns = log_time_ns
        if not isinstance(data, bytes):
            data = bytes(data)
        if self._oldest_pending_t is None:
            self._oldest_pending_t = time.monotonic()
        self._pending.append((t['channel_id'], int(log_time_ns), int(publish_time_ns), data))
        self._pending_bytes_in += len(data) + _MSG_RECORD_OVERHEAD
        due = (self._pending_bytes_in - self._pending_bytes_out >= self.chunk_size)
        if self._background:
            if due:
                self._wake.set()
        elif due or time.monotonic() - self._oldest_pending_t >= self.flush_period_s:
            self.flush()

    def flush(self) -> None:
        """Close the chunk in progress now (flush + fsync)."""
        self._enter()
        try:
            with self._lock:
                if not self._closed:
                    self._flush_locked()
        finally:
            self._leave()

    def close(self) -> None:
        """Write the pending messages, the MCAP summary/footer and the final metadata.yaml.

        Idempotent; safe to call from a signal handler (see module docstring).
        """
        if self._closed:
            return
        if getattr(self._tls, 'depth', 0):
            # A signal handler interrupted add_topic()/flush() in this thread: finish it first.
            self._close_deferred = True
            return
        self._stop.set()
        self._wake.set()
        self._enter()
        try:
            with self._lock:
                if self._closed:
                    return
                self._closing = True
                doc = None
                try:
                    try:
                        self._flush_locked()
                    finally:  # even if the disk is full: the final metadata.yaml still gets written
                        doc = self._metadata_doc(final=True)
                    self._mcap.add_metadata('rosbag2', {
                        'serialized_metadata': _meta.dump_metadata(
                            doc['rosbag2_bagfile_information'])})
                    self._mcap.finish()
                    self._file.flush()
                    self._sync()
                    self.bytes_written = self._file.tell()
                finally:
                    self._closed = True
                    try:
                        self._file.close()
                    except Exception:  # pragma: no cover
                        pass
                if doc is not None:
                    _meta.write_metadata_atomic(self.path, doc, fsync=self._fsync)
        finally:
            self._tls.depth = 0
        th = self._thread
        if th is not None and th is not threading.current_thread():
            th.join(timeout=5.0)

    def stats(self) -> dict:
        """Messages per topic already in closed chunks, messages still pending, chunks written."""
        return {'topics': dict(self._counts), 'pending': len(self._pending),
                'chunks_written': self.chunks_written, 'closed': self._closed}

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close()
        return False

    def __del__(self):  # best effort; close() is the API
        try:
            if not self._closed:
                self.close()
        except Exception:
            pass

    # ------------------------------------------------------------------ internals
    def _enter(self):
        self._tls.depth = getattr(self._tls, 'depth', 0) + 1

    def _leave(self):
        self._tls.depth = max(0, getattr(self._tls, 'depth', 1) - 1)
        if self._tls.depth == 0 and self._close_deferred and not self._closed:
            self._close_deferred = False
            self.close()

    def _check_open(self):
        if self._closed:
            raise BagWriterError('bag %s is closed' % self.path)

    def _sync(self):
        if self._fsync:
            os.fsync(self._file.fileno())

    def _flush_locked(self):
        """Move every pending message into chunks, close the last chunk, flush + fsync."""
        if not self._pending:
            return
        self._oldest_pending_t = None
        q = self._pending
        add = self._mcap.add_message
        seq = self._seq
        by_channel = self._by_channel
        counts = self._counts
        nbytes = 0
        tmin, tmax = self._t_min, self._t_max
        n = len(q)
        for _ in range(n):
            cid, tlog, tpub, data = q.popleft()
            s = seq[cid] = seq[cid] + 1
            add(channel_id=cid, log_time=tlog, data=data, publish_time=tpub, sequence=s)
            counts[by_channel[cid]] += 1
            nbytes += len(data) + _MSG_RECORD_OVERHEAD
            if tmin is None or tlog < tmin:
                tmin = tlog
            if tmax is None or tlog > tmax:
                tmax = tlog
        self._t_min, self._t_max = tmin, tmax
        self._pending_bytes_out += nbytes
        if self._pending and self._oldest_pending_t is None:
            self._oldest_pending_t = time.monotonic()
        self._mcap.flush()  # closes the chunk (CRC'd) + message indexes, flushes the stream
        self._sync()
        self.chunks_written += 1
        now = time.monotonic()
        if not self._closing and now - self._last_meta_t >= self.metadata_period_s:
            self._last_meta_t = now
            self._write_provisional_metadata()

    def _flusher(self):
        # Poll every flush_period/20 and flush once the oldest pending message is
        # flush_period - 2 polls old: the in-memory tail stays below flush_period_s even with
        # some scheduling latency.
        poll = min(0.05, self.flush_period_s / 20.0)
        age_due = self.flush_period_s - 2.0 * poll
        while not self._stop.is_set():
            self._wake.wait(poll)
            self._wake.clear()
            if self._stop.is_set():
                break
            t0 = self._oldest_pending_t
            due = (self._pending_bytes_in - self._pending_bytes_out >= self.chunk_size or
                   (t0 is not None and time.monotonic() - t0 >= age_due))
            if not due:
                continue
            try:
                with self._lock:
                    if self._closed:
                        break
                    self._flush_locked()
            except BaseException as e:  # pragma: no cover - disk full etc.
                self._error = e
                break

    def _metadata_doc(self, final: bool) -> dict:
        custom = dict(self._custom)
        custom['dcm_walking.bag.state'] = 'closed' if final else 'recording'
        return _meta.build_metadata(
            relative_file=self.mcap_name, topics=list(self._topics.values()),
            counts=self._counts, start_ns=self._t_min, end_ns=self._t_max, custom_data=custom)

    def _write_provisional_metadata(self):
        _meta.write_metadata_atomic(self.path, self._metadata_doc(final=False), fsync=self._fsync)
