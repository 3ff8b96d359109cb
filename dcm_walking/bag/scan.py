"""Tolerant sequential MCAP scanner: reads complete and truncated/damaged files alike.

It walks the data section record by record (never trusting the summary), validates the CRC of
every chunk, skips chunks that fail (counted in ``bad_chunks`` / ``bytes_dropped``) and stops at the
first incomplete record (a file cut short).  Schema/Channel records are accepted both outside
chunks (as BagWriter writes them) and inside chunks (as rosbags / other writers do).
"""
from __future__ import annotations

import mmap
import os
import struct
import zlib
from dataclasses import dataclass, field
from io import BytesIO
from typing import Iterator

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Footer, Header, Schema

MAGIC = b'\x89MCAP0\r\n'
_U8Q = struct.Struct('<BQ')
_MSG_HDR = struct.Struct('<HIQQ')
_VALID_OPCODES = {int(o) for o in Opcode}


class BagFormatError(ValueError):
    pass


@dataclass
class ScanResult:
    path: str
    file_size: int = 0
    profile: str = ''
    library: str = ''
    complete: bool = False            # Footer + trailing magic present (written by a clean close)
    data_end_seen: bool = False
    good_bytes: int = 0               # file offset up to which records were read intact
    bad_chunks: int = 0
    bad_chunk_bytes: int = 0
    chunks: int = 0
    stop_reason: str = ''             # '' (clean), 'truncated', 'garbage'
    schemas: dict = field(default_factory=dict)     # id -> mcap Schema
    channels: dict = field(default_factory=dict)    # id -> mcap Channel
    metadata_records: dict = field(default_factory=dict)  # name -> dict

    @property
    def truncated(self) -> bool:
        return not self.complete

    @property
    def bytes_dropped(self) -> int:
        return (self.file_size - self.good_bytes) + self.bad_chunk_bytes


def _parse_inner(data: bytes, res: ScanResult, out: list) -> None:
    """Records of a decompressed chunk -> out as (channel_id, seq, log, pub, payload)."""
    n = len(data)
    pos = 0
    mv = memoryview(data)
    while pos < n:
        if pos + 9 > n:
            raise BagFormatError('chunk record header cut')
        op, length = _U8Q.unpack_from(data, pos)
        start = pos + 9
        end = start + length
        if end > n:
            raise BagFormatError('chunk record cut')
        if op == Opcode.MESSAGE:
            if length < 22:
                raise BagFormatError('short message record')
            cid, seq, tlog, tpub = _MSG_HDR.unpack_from(data, start)
            out.append((cid, seq, tlog, tpub, bytes(mv[start + 22:end])))
        elif op == Opcode.SCHEMA:
            s = Schema.read(ReadDataStream(BytesIO(bytes(mv[start:end]))))
            res.schemas.setdefault(s.id, s)
        elif op == Opcode.CHANNEL:
            c = Channel.read(ReadDataStream(BytesIO(bytes(mv[start:end]))))
            res.channels.setdefault(c.id, c)
        pos = end


def _decompress(chunk: Chunk) -> bytes:
    if chunk.compression == 'zstd':
        import zstandard
        return zstandard.ZstdDecompressor().decompress(chunk.data,
                                                       max_output_size=chunk.uncompressed_size)
    if chunk.compression == 'lz4':
        import lz4.frame
        return lz4.frame.decompress(chunk.data)
    if chunk.compression == '':
        return chunk.data
    raise BagFormatError('unsupported chunk compression %r' % chunk.compression)


def scan(path: str, *, with_messages: bool = True) -> Iterator[tuple]:
    """Generator over a .mcap file.

    Yields ('message', ScanResult, (channel_id, seq, log_ns, pub_ns, payload)) for every message of
    every intact chunk (and un-chunked messages), in file order, and finally ('end', ScanResult, None).
    Schemas/channels are available in ScanResult as they are met (always before their messages in a
    valid file).  with_messages=False still validates every chunk's CRC but yields no messages.
    """
    res = ScanResult(path=path)
    size = os.path.getsize(path)
    res.file_size = size
    if size == 0:
        res.stop_reason = 'truncated'
        yield ('end', res, None)
        return
    with open(path, 'rb') as f:
        mm = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
        try:
            if size < 8 or mm[:8] != MAGIC:
                if MAGIC.startswith(bytes(mm[:min(8, size)])):
                    res.stop_reason = 'truncated'
                    yield ('end', res, None)
                    return
                raise BagFormatError('%s is not an MCAP file (bad magic)' % path)
            pos = 8
            res.good_bytes = 8
            while True:
                if pos + 9 > size:  # no Footer met: the file was cut short
                    res.stop_reason = 'truncated'
                    break
                op, length = _U8Q.unpack_from(mm, pos)
                if op not in _VALID_OPCODES and op < 0x80:
                    res.stop_reason = 'garbage'
                    break
                start = pos + 9
                end = start + length
                if end > size:
                    res.stop_reason = 'truncated'
                    break
                body = mm[start:end]
                if op == Opcode.CHUNK:
                    res.chunks += 1
                    msgs: list = []
                    try:
                        ch = Chunk.read(ReadDataStream(BytesIO(body)))
                        raw = _decompress(ch)
                        if ch.uncompressed_crc != 0 and zlib.crc32(raw) != ch.uncompressed_crc:
                            raise BagFormatError('chunk CRC mismatch')
                        if len(raw) != ch.uncompressed_size:
                            raise BagFormatError('chunk size mismatch')
                        _parse_inner(raw, res, msgs)
                    except Exception:  # bad CRC, bad compression frame, bad inner records
                        res.bad_chunks += 1
                        res.bad_chunk_bytes += end - pos
                        msgs = []
                    if with_messages:
                        for m in msgs:
                            yield ('message', res, m)
                elif op == Opcode.MESSAGE:
                    if length >= 22:
                        cid, seq, tlog, tpub = _MSG_HDR.unpack_from(mm, start)
                        if with_messages:
                            yield ('message', res, (cid, seq, tlog, tpub, bytes(body[22:])))
                elif op == Opcode.SCHEMA:
                    s = Schema.read(ReadDataStream(BytesIO(body)))
                    res.schemas.setdefault(s.id, s)
                elif op == Opcode.CHANNEL:
                    c = Channel.read(ReadDataStream(BytesIO(body)))
                    res.channels.setdefault(c.id, c)
                elif op == Opcode.HEADER:
                    h = Header.read(ReadDataStream(BytesIO(body)))
                    res.profile, res.library = h.profile, h.library
                elif op == Opcode.METADATA:
                    try:
                        from mcap.records import Metadata
                        md = Metadata.read(ReadDataStream(BytesIO(body)))
                        res.metadata_records[md.name] = dict(md.metadata)
                    except Exception:
                        pass
                elif op == Opcode.DATA_END:
                    res.data_end_seen = True
                elif op == Opcode.FOOTER:
                    Footer.read(ReadDataStream(BytesIO(body)))
                    pos = end
                    res.good_bytes = pos
                    if mm[pos:pos + 8] == MAGIC:
                        res.complete = True
                        res.good_bytes = pos + 8
                        res.stop_reason = ''
                    else:
                        res.stop_reason = 'truncated'
                    break
                pos = end
                res.good_bytes = pos
        finally:
            mm.close()
    yield ('end', res, None)


def scan_all(path: str, *, with_messages: bool = True) -> tuple[ScanResult, list]:
    """Run scan() to the end; returns (ScanResult, [message tuples])."""
    msgs = []
    res = None
    for kind, r, m in scan(path, with_messages=with_messages):
        res = r
        if kind == 'message':
            msgs.append(m)
    return res, msgs
