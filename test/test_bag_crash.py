"""Crash safety: SIGKILL of a recording process, files cut at arbitrary bytes, corrupted chunks."""
import os
import random
import shutil
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from dcm_walking.bag import BagWriter, inspect, read_messages, recover
from dcm_walking.bag import samples as S

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
JS_TYPE = 'sensor_msgs/msg/JointState'

CHILD = textwrap.dedent('''
    import sys, time
    from dcm_walking.bag import BagWriter
    from dcm_walking.bag import samples as S
    path, rate = sys.argv[1], float(sys.argv[2])
    w = BagWriter(path, flush_period_s=1.0)
    S.add_sample_topics(w)
    t = time.time_ns()
    w.write('/robot_description', S.serialize(S.string('<robot name="iCub"/>'), 'std_msgs/msg/String'), t)
    w.write('/tf_static', S.serialize(S.tf_message(t, 2), 'tf2_msgs/msg/TFMessage'), t)
    proto = S.joint_state(t, 0)
    print('ready', t, flush=True)
    period = 1.0 / rate
    k = 0
    t_next = time.monotonic()
    while True:
        now = time.time_ns()
        proto.header.stamp.sec, proto.header.stamp.nanosec = now // 10**9, now % 10**9
        proto.effort[0] = k
        w.write('/joint_states', S.serialize(proto, 'sensor_msgs/msg/JointState'), now)
        k += 1
        t_next += period
        d = t_next - time.monotonic()
        if d > 0:
            time.sleep(d)
''')


def _check_readable(path, expect_total):
    """The (recovered) bag reads with rosbags and with mcap + mcap_ros2 (CRCs validated)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.rosbag2 import Reader
    ts = S.typestore()
    with Reader(path) as r:
        assert r.message_count == expect_total
        n = 0
        for c, t, raw in r.messages():
            ts.deserialize_cdr(raw, c.msgtype)
            n += 1
        assert n == expect_total
        conns = {c.topic: c for c in r.connections}
    mcap_file = os.path.join(path, os.path.basename(path) + '_0.mcap')
    with open(mcap_file, 'rb') as f:
        rd = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        assert sum(1 for _ in rd.iter_decoded_messages()) == expect_total
    return conns


def test_sigkill_loses_at_most_about_one_second(tmp_path):
    from rosbags.interfaces import QosDurability
    N = 4.0
    rate = 200.0
    path = str(tmp_path / 'killed')
    env = dict(os.environ, PYTHONPATH=REPO + os.pathsep + os.environ.get('PYTHONPATH', ''))
    p = subprocess.Popen([sys.executable, '-c', CHILD, path, str(rate)], env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = p.stdout.readline()
        assert line.startswith('ready'), (line, p.stderr.read())
        t_first = int(line.split()[1])
        time.sleep(max(0.0, N + 0.05 - (time.time_ns() - t_first) * 1e-9))
        t_kill = time.time_ns()
        p.send_signal(signal.SIGKILL)
        p.wait(10)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(10)
    assert p.returncode == -signal.SIGKILL
    assert os.path.isfile(os.path.join(path, 'metadata.yaml'))

    rep = inspect(path)
    assert rep.truncated and rep.bad_chunks == 0
    js = rep.topics['/joint_states']
    span = (rep.last_time_ns - rep.first_time_ns) * 1e-9
    tail_lost = (t_kill - rep.last_time_ns) * 1e-9
    print('recovered %d joint_states, %.3f s, tail lost %.3f s, %d bytes dropped' %
          (js, span, tail_lost, rep.bytes_dropped))
    assert span >= N - 1.0, rep
    assert tail_lost <= 1.1, rep
    assert js >= (N - 1.0) * rate * 0.9
    assert rep.topics['/tf_static'] == 1 and rep.topics['/robot_description'] == 1

    out = recover(path)
    assert out.out_path == path + '_recovered'
    assert out.messages_recovered == rep.messages_recovered
    conns = _check_readable(out.out_path, rep.messages_recovered)
    assert conns['/tf_static'].ext.offered_qos_profiles[0].durability == QosDurability.TRANSIENT_LOCAL
    assert conns['/robot_description'].ext.offered_qos_profiles[0].durability == \
        QosDurability.TRANSIENT_LOCAL
    assert not inspect(out.out_path).truncated
    # the message stream is intact and in order: effort[0] counts 0, 1, 2, ...
    ts = S.typestore()
    ks = [int(ts.deserialize_cdr(d, JS_TYPE).effort[0])
          for _, _, _, d in read_messages(out.out_path, '/joint_states')]
    assert ks == list(range(len(ks)))


def _chunked_bag(path, n_chunks=8, per_chunk=50):
    """A complete bag with exactly per_chunk /joint_states messages per chunk."""
    w = BagWriter(path, background=False, flush_period_s=3600.0, chunk_size=1 << 30)
    S.add_sample_topics(w)
    msgs = []
    for k in range(n_chunks * per_chunk):
        t = 1_000_000_000 + k * 5_000_000
        d = S.serialize(S.joint_state(t, k), JS_TYPE)
        w.write('/joint_states', d, t)
        msgs.append(('/joint_states', JS_TYPE, t, d))
        if (k + 1) % per_chunk == 0:
            w.flush()
    w.close()
    assert w.chunks_written == n_chunks
    return msgs


def _chunk_ends(mcap_file):
    from mcap.reader import make_reader
    with open(mcap_file, 'rb') as f:
        idx = make_reader(f).get_summary().chunk_indexes
    return sorted(ci.chunk_start_offset + ci.chunk_length for ci in idx)


def test_truncated_at_random_bytes(tmp_path):
    per_chunk = 50
    src = str(tmp_path / 'full')
    msgs = _chunked_bag(src, per_chunk=per_chunk)
    mcap_file = os.path.join(src, 'full_0.mcap')
    size = os.path.getsize(mcap_file)
    ends = _chunk_ends(mcap_file)
    rng = random.Random(1234)
    cuts = sorted({0, 5, 8, 20, 200, ends[0] - 1, ends[0], ends[0] + 7, ends[3] + 1, ends[-1] + 3,
                   size - 40, size - 1} | {rng.randrange(8, size) for _ in range(8)})
    prev = -1
    for i, cut in enumerate(cuts):
        bag = str(tmp_path / ('cut%02d' % i))
        os.makedirs(bag)
        shutil.copy(os.path.join(src, 'metadata.yaml'), bag)
        with open(mcap_file, 'rb') as f, open(os.path.join(bag, 'full_0.mcap'), 'wb') as g:
            g.write(f.read(cut))
        expected = per_chunk * sum(1 for e in ends if e <= cut)
        rep = inspect(bag)
        assert rep.truncated, cut
        assert rep.bad_chunks == 0
        assert rep.messages_recovered == expected, (cut, rep)
        assert rep.messages_recovered >= prev
        prev = rep.messages_recovered
        assert rep.bytes_dropped <= cut and rep.file_size == cut
        assert list(read_messages(bag)) == msgs[:expected]
        out = recover(bag, str(tmp_path / ('rec%02d' % i)))
        assert out.messages_recovered == expected
        if expected:
            conns = _check_readable(out.out_path, expected)
            assert set(conns) == {t for t, _, _ in S.TOPICS}
        assert list(read_messages(out.out_path)) == msgs[:expected]


def test_corrupted_chunk_is_skipped(tmp_path):
    per_chunk = 50
    src = str(tmp_path / 'full')
    msgs = _chunked_bag(src, n_chunks=5, per_chunk=per_chunk)
    mcap_file = os.path.join(src, 'full_0.mcap')
    ends = _chunk_ends(mcap_file)
    data = bytearray(open(mcap_file, 'rb').read())
    data[ends[2] - 100] ^= 0xFF  # inside the compressed payload of chunk 2
    bad = str(tmp_path / 'bad')
    os.makedirs(bad)
    shutil.copy(os.path.join(src, 'metadata.yaml'), bad)
    with open(os.path.join(bad, 'full_0.mcap'), 'wb') as f:
        f.write(data[:ends[-1] + 10])  # and cut short
    rep = inspect(bad)
    assert rep.truncated and rep.bad_chunks == 1
    assert rep.messages_recovered == 4 * per_chunk
    with pytest.warns(RuntimeWarning, match='1 damaged chunk'):   # skipped, but not silently
        got = list(read_messages(bad))
    assert got == msgs[:2 * per_chunk] + msgs[3 * per_chunk:]
    out = recover(bad)
    _check_readable(out.out_path, 4 * per_chunk)


def test_close_from_signal_handler(tmp_path):
    """The recorder calls close() from its SIGINT/SIGTERM path; what was written is complete."""
    path = str(tmp_path / 'sig')
    w = BagWriter(path)
    S.add_sample_topics(w)
    old = signal.signal(signal.SIGUSR1, lambda *_: w.close())
    try:
        d = S.serialize(S.joint_state(1, 0), JS_TYPE)
        n = 0
        for k in range(3000):
            if w.closed:
                break
            w.write('/joint_states', d, 10**9 + k)
            n += 1
            if k == 1500:
                os.kill(os.getpid(), signal.SIGUSR1)
    finally:
        signal.signal(signal.SIGUSR1, old)
    assert w.closed
    w.close()
    rep = inspect(path)
    assert not rep.truncated and rep.messages_recovered == n
    _check_readable(path, n)


@pytest.mark.parametrize('bad', ['/work/definitely/missing/bag'])
def test_cli_recover_errors_and_help(tmp_path, bad):
    env = dict(os.environ, PYTHONPATH=REPO + os.pathsep + os.environ.get('PYTHONPATH', ''))
    p = subprocess.run([sys.executable, '-m', 'dcm_walking.bag', 'recover', bad], env=env,
                       capture_output=True, text=True)
    assert p.returncode == 2 and 'no bag' in p.stderr
    src = str(tmp_path / 'full')
    _chunked_bag(src, n_chunks=2, per_chunk=10)
    p = subprocess.run([sys.executable, '-m', 'dcm_walking.bag', 'recover', src, '--out',
                        str(tmp_path / 'o')], env=env, capture_output=True, text=True, check=True)
    assert 'Recovered to' in p.stdout and 'complete' in p.stdout
    assert inspect(str(tmp_path / 'o')).messages_recovered == 20
