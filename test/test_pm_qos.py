"""The CPU latency request walk.py holds for a run (dcm_walking/tools/pm_qos.py): what it writes,
how long it holds, and what it says where it may not."""
import os
import struct

import pytest

from dcm_walking.tools import pm_qos


def test_parse():
    assert pm_qos.parse('auto') == 'auto' and pm_qos.parse('off') == 'off'
    assert pm_qos.parse('0') == 0 and pm_qos.parse('50') == 50
    for bad in ('-1', '1000001', 'x', '1.5', ''):
        with pytest.raises(ValueError, match='not auto, off'):
            pm_qos.parse(bad)


def test_the_request_is_written_and_held_until_closed(tmp_path):
    """The kernel's interface: a 32-bit value written to the open file, the request held while it
    stays open. A regular file stands for /dev/cpu_dma_latency here."""
    f = tmp_path / 'cpu_dma_latency'
    f.write_bytes(b'')
    req, line = pm_qos.hold('auto', str(f))
    assert struct.unpack('i', f.read_bytes()) == (0,)
    assert line == 'cpu idle: %s held at 0 us while the run lasts' % f
    fd = req._fd
    os.fstat(fd)                       # still open
    req.close()
    with pytest.raises(OSError):
        os.fstat(fd)
    req.close()                        # twice is harmless
    f.write_bytes(b'')
    req, _ = pm_qos.hold(20, str(f))
    assert struct.unpack('i', f.read_bytes()) == (20,) and req.us == 20
    req.close()


def test_off_leaves_the_kernel_alone(tmp_path):
    assert pm_qos.hold('off', str(tmp_path / 'absent')) == (None, None)


def test_where_it_may_not_auto_notes_it_and_a_value_is_an_error(tmp_path):
    absent = str(tmp_path / 'absent')
    req, line = pm_qos.hold('auto', absent)
    assert req is None and line.startswith('note: --cpu-dma-latency auto: %s' % absent)
    with pytest.raises(ValueError, match='--cpu-dma-latency 0: .*--cpu-dma-latency off runs without'):
        pm_qos.hold(0, absent)
