"""BagWriter round trip: rosbags Reader, mcap + mcap_ros2, Foxglove's JS decoders, QoS, metadata."""
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
import yaml

from dcm_walking import contract
from dcm_walking.bag import BagWriter, inspect, open_reader, read_messages
from dcm_walking.bag import samples as S

HERE = os.path.dirname(os.path.abspath(__file__))
JS_DIR = os.path.join(HERE, 'js')
REPO = os.path.dirname(HERE)

T0 = 1_700_000_000_000_000_000
URDF = '<robot name="iCub">' + '<link name="l"/>' * 500 + '</robot>'
N_JS = 300


def _write_bag(path, compression='zstd', chunk_size=64 * 1024):
    """A bag with contract topics/QoS; returns {topic: [(t, cdr)]} as written."""
    written = {}
    with BagWriter(path, compression=compression, chunk_size=chunk_size) as w:
        for name in ('/joint_states', '/ft/l_foot/wrench', '/tf', '/tf_static', '/robot_description'):
            spec = contract.topic(name)
            w.add_topic(name, spec.type, spec.qos)

        def put(topic, msg, t):
            cdr = S.serialize(msg, contract.topic(topic).type)
            w.write(topic, cdr, t)
            written.setdefault(topic, []).append((t, cdr))

        put('/robot_description', S.string(URDF), T0)
        put('/tf_static', S.tf_message(T0, n=2, frame='root_link'), T0)
        for k in range(N_JS):
            t = T0 + (k + 1) * 10_000_000
            put('/joint_states', S.joint_state(t, k), t)
            put('/ft/l_foot/wrench', S.wrench(t, k), t)
            if k % 2 == 0:
                put('/tf', S.tf_message(t, n=4), t)
    return written


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    path = str(tmp_path_factory.mktemp('bags') / 'run')
    written = _write_bag(path)
    return path, written


def _mcap(path):
    return os.path.join(path, os.path.basename(path) + '_0.mcap')


def test_layout_and_metadata(bag):
    path, written = bag
    assert sorted(os.listdir(path)) == ['metadata.yaml', 'run_0.mcap']
    info = yaml.safe_load(open(os.path.join(path, 'metadata.yaml')))['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['run_0.mcap']
    total = sum(len(v) for v in written.values())
    assert info['message_count'] == total
    counts = {t['topic_metadata']['name']: t['message_count'] for t in info['topics_with_message_count']}
    assert counts == {k: len(v) for k, v in written.items()}
    assert info['starting_time']['nanoseconds_since_epoch'] == T0
    assert info['duration']['nanoseconds'] == N_JS * 10_000_000
    assert info['custom_data']['dcm_walking.bag.state'] == 'closed'
    qos = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles'][0]
           for t in info['topics_with_message_count']}
    assert qos['/tf_static']['durability'] == 'transient_local'
    assert qos['/robot_description']['durability'] == 'transient_local'
    assert qos['/robot_description']['depth'] == 1
    assert qos['/joint_states']['durability'] == 'volatile'


def test_rosbags_reader(bag):
    from rosbags.interfaces import QosDurability
    from rosbags.rosbag2 import Reader
    path, written = bag
    ts = S.typestore()
    with Reader(path) as r:
        conns = {c.topic: c for c in r.connections}
        assert set(conns) == set(written)
        assert r.message_count == sum(len(v) for v in written.values())
        for topic, c in conns.items():
            assert c.msgcount == len(written[topic])
            assert c.msgdef.data.startswith(S.typestore().generate_msgdef(c.msgtype, ros_version=2)[0][:20])
        q = conns['/tf_static'].ext.offered_qos_profiles
        assert q and q[0].durability == QosDurability.TRANSIENT_LOCAL
        assert conns['/joint_states'].ext.offered_qos_profiles[0].durability == QosDurability.VOLATILE
        got = {}
        for c, t, raw in r.messages():
            got.setdefault(c.topic, []).append((t, bytes(raw)))
    assert got == written  # same messages, same order per topic, same timestamps
    js = ts.deserialize_cdr(written['/joint_states'][7][1], 'sensor_msgs/msg/JointState')
    ref = S.joint_state(T0 + 8 * 10_000_000, 7)
    assert js.name == ref.name
    np.testing.assert_array_equal(js.position, ref.position)
    assert js.header.stamp.sec == ref.header.stamp.sec
    urdf = ts.deserialize_cdr(written['/robot_description'][0][1], 'std_msgs/msg/String')
    assert urdf.data == URDF


@pytest.mark.filterwarnings('ignore::DeprecationWarning')
def test_mcap_ros2_decoder(bag):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from mcap_ros2.reader import read_ros2_messages
    path, written = bag
    with open(_mcap(path), 'rb') as f:
        r = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summ = r.get_summary()
        assert summ.statistics.message_count == sum(len(v) for v in written.values())
        assert {s.encoding for s in summ.schemas.values()} == {'ros2msg'}
        assert {c.message_encoding for c in summ.channels.values()} == {'cdr'}
        assert r.get_header().profile == 'ros2'
        ch = {c.topic: c for c in summ.channels.values()}
        assert 'transient_local' in ch['/tf_static'].metadata['offered_qos_profiles']
        counts = {}
        for schema, channel, message, decoded in r.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == '/ft/l_foot/wrench' and counts[channel.topic] == 5:
                assert decoded.wrench.force.z == pytest.approx(304.0)
                assert decoded.header.frame_id == 'l_foot_ft_sensor'
    assert counts == {k: len(v) for k, v in written.items()}
    n = 0
    for m in read_ros2_messages(_mcap(path), topics=['/tf']):
        n += 1
        assert m.ros_msg.transforms[3].child_frame_id == 'link_3'
    assert n == len(written['/tf'])


def test_read_messages_and_open_reader(bag):
    path, written = bag
    got = {}
    for topic, typ, t, cdr in read_messages(path):
        assert typ == contract.topic(topic).type
        got.setdefault(topic, []).append((t, cdr))
    assert got == written
    assert [t for _, _, t, _ in read_messages(path, '/tf_static')] == [T0]
    with open_reader(path) as r:
        assert r.topics['/joint_states'] == 'sensor_msgs/msg/JointState'
        msgs = [m for _, _, _, m in r.messages(['/joint_states'])]
    assert len(msgs) == N_JS and msgs[-1].effort[1] == pytest.approx(0.1 + N_JS - 1)
    rep = inspect(path)
    assert not rep.truncated and rep.bad_chunks == 0 and rep.bytes_dropped == 0
    assert rep.messages_recovered == sum(len(v) for v in written.values())


def test_metadata_exists_right_after_open(tmp_path):
    path = str(tmp_path / 'live')
    w = BagWriter(path, metadata_period_s=0.0)
    try:
        meta = os.path.join(path, 'metadata.yaml')
        assert os.path.isfile(meta)
        info = yaml.safe_load(open(meta))['rosbag2_bagfile_information']
        assert info['version'] == 9 and info['custom_data']['dcm_walking.bag.state'] == 'recording'
        spec = contract.topic('/tf_static')
        w.add_topic('/tf_static', spec.type, spec.qos)
        info = yaml.safe_load(open(meta))['rosbag2_bagfile_information']
        tm = info['topics_with_message_count'][0]['topic_metadata']
        assert tm['name'] == '/tf_static'
        assert tm['offered_qos_profiles'][0]['durability'] == 'transient_local'
        w.write('/tf_static', S.serialize(S.tf_message(T0), spec.type), T0)
        w.flush()
        info = yaml.safe_load(open(meta))['rosbag2_bagfile_information']
        assert info['message_count'] == 1  # provisional metadata refreshed at flushes
        # while still open: the data written so far is readable (no footer yet)
        rep = inspect(path)
        assert rep.truncated and rep.messages_recovered == 1
    finally:
        w.close()
    w.close()  # idempotent
    assert not inspect(path).truncated


def test_compression_none_and_lz4(tmp_path):
    from rosbags.rosbag2 import Reader
    for comp in ('none', 'lz4'):
        path = str(tmp_path / comp)
        written = _write_bag(path, compression=comp, chunk_size=16 * 1024)
        with Reader(path) as r:
            assert r.message_count == sum(len(v) for v in written.values())


def test_cli_info(bag):
    path, written = bag
    env = dict(os.environ, PYTHONPATH=REPO + os.pathsep + os.environ.get('PYTHONPATH', ''))
    out = subprocess.run([sys.executable, '-m', 'dcm_walking.bag', 'info', path], env=env,
                         capture_output=True, text=True, check=True).stdout
    assert 'complete' in out and '/joint_states' in out and 'Count: %d' % N_JS in out
    out = subprocess.run([sys.executable, '-m', 'dcm_walking.bag', 'info', path, '--json'], env=env,
                         capture_output=True, text=True, check=True).stdout
    d = json.loads(out)
    assert d['truncated'] is False and d['topics']['/tf'] == len(written['/tf'])
    h = subprocess.run([sys.executable, '-m', 'dcm_walking.bag', 'recover', '--help'], env=env,
                       capture_output=True, text=True, check=True).stdout
    assert '--out' in h


def _npm_ready():
    if shutil.which('node') is None or shutil.which('npm') is None:
        pytest.skip('node/npm not installed: Foxglove JS decoder check not run')
    if not os.path.isdir(os.path.join(JS_DIR, 'node_modules', '@mcap', 'core')):
        cmd = ['npm', 'ci', '--no-audit', '--no-fund']
        if not os.path.isfile(os.path.join(JS_DIR, 'package-lock.json')):
            cmd[1] = 'install'
        subprocess.run(cmd, cwd=JS_DIR, check=True, capture_output=True, timeout=240)


@pytest.mark.parametrize('mode', ['indexed', 'stream'])
def test_foxglove_js_decoders(bag, mode):
    """@mcap/core + @foxglove/rosmsg + @foxglove/rosmsg2-serialization: Foxglove's own decoding path."""
    _npm_ready()
    path, written = bag
    cmd = ['node', 'read_bag.mjs', _mcap(path)] + (['--stream'] if mode == 'stream' else [])
    p = subprocess.run(cmd, cwd=JS_DIR, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d['profile'] == 'ros2' and d['compression'] == ['zstd']
    assert {k: v['count'] for k, v in d['topics'].items()} == {k: len(v) for k, v in written.items()}
    js = d['topics']['/joint_states']
    assert js['type'] == 'sensor_msgs/msg/JointState' and js['schemaEncoding'] == 'ros2msg'
    ref = S.joint_state(T0 + 10_000_000, 0)
    assert js['first']['name'][:3] == ref.name[:3]
    assert js['first']['position'][:3] == pytest.approx(list(ref.position[:3]))
    assert js['first']['header']['stamp'] == {'sec': ref.header.stamp.sec,
                                              'nanosec': ref.header.stamp.nanosec}
    assert d['topics']['/robot_description']['first']['data'].startswith('<robot name="iCub">')
    assert 'transient_local' in d['topics']['/tf_static']['offeredQos']


def test_foxglove_js_reads_recovered_bag(tmp_path):
    """A bag cut mid-chunk, recovered, decodes with Foxglove's readers; the raw cut file streams too."""
    from dcm_walking.bag import recover
    _npm_ready()
    src = str(tmp_path / 'src')
    written = _write_bag(src, chunk_size=8 * 1024)
    f = _mcap(src)
    cut = str(tmp_path / 'cut')
    os.makedirs(cut)
    shutil.copy(os.path.join(src, 'metadata.yaml'), cut)
    data = open(f, 'rb').read()
    with open(os.path.join(cut, 'src_0.mcap'), 'wb') as g:
        g.write(data[:len(data) * 2 // 3])
    rep = recover(cut, str(tmp_path / 'rec'))
    assert rep.truncated and 0 < rep.messages_recovered < sum(len(v) for v in written.values())
    p = subprocess.run(['node', 'read_bag.mjs', _mcap(rep.out_path)], cwd=JS_DIR,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert {k: v['count'] for k, v in d['topics'].items()} == rep.topics
    # Foxglove's streaming reader on the raw truncated file: all intact messages, then stops.
    p = subprocess.run(['node', 'read_bag.mjs', os.path.join(cut, 'src_0.mcap'), '--stream'],
                       cwd=JS_DIR, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d['done'] is False and d['messages'] == rep.messages_recovered
