"""Build the same non-trivial message twice: as a dcm_walking.ros.msg object and as a rosbags one."""
import random

import numpy as np

from dcm_walking.ros import _msggen

_NP = {'float64': np.float64, 'float32': np.float32, 'int8': np.int8, 'uint8': np.uint8,
       'int16': np.int16, 'uint16': np.uint16, 'int32': np.int32, 'uint32': np.uint32,
       'int64': np.int64, 'uint64': np.uint64, 'bool': np.bool_, 'byte': np.uint8, 'char': np.uint8}
_STRINGS = ['', 'a', 'ab', 'abc', 'abcd', 'l_sole', 'root_link_imu_frame', 'x' * 33]


def _value(rng, base):
    if base == 'string':
        return rng.choice(_STRINGS)
    if base == 'bool':
        return rng.random() < 0.5
    if base.startswith('float'):
        v = rng.uniform(-1e3, 1e3)
        return float(np.float32(v)) if base == 'float32' else v
    lo, hi = {'int8': (-128, 127), 'uint8': (0, 255), 'byte': (0, 127), 'char': (0, 255),
              'int16': (-2**15, 2**15 - 1), 'uint16': (0, 2**16 - 1), 'int32': (-2**31, 2**31 - 1),
              'uint32': (0, 2**32 - 1), 'int64': (-2**63, 2**63 - 1), 'uint64': (0, 2**64 - 1)}[base]
    return rng.randint(lo, hi)


def build(type_name, rng, depth=0, seq_len=None):
    """Return (dds_msg, rosbags_msg) with random content; sequences get 0..4 elements."""
    ts = _msggen.typestore()
    cls = _msggen.get_message(type_name)
    rcls = ts.types[type_name]
    dds_kw, rb_kw = {}, {}
    for fn, (nt, desc) in ts.fielddefs[type_name][1]:
        n = int(nt)
        if n == 1:
            v = _value(rng, desc[0])
            dds_kw[fn], rb_kw[fn] = v, v
        elif n == 2:
            dds_kw[fn], rb_kw[fn] = build(desc, rng, depth + 1, seq_len)
        else:
            (snt, sdesc), cnt = desc
            k = cnt if n == 3 else (seq_len if seq_len is not None else rng.randint(0, 4))
            if int(snt) == 1:
                vals = [_value(rng, sdesc[0]) for _ in range(k)]
                dds_kw[fn] = vals
                rb_kw[fn] = (vals if sdesc[0] == 'string' else np.array(vals, dtype=_NP[sdesc[0]]))
            else:
                pairs = [build(sdesc, rng, depth + 1, seq_len) for _ in range(k)]
                dds_kw[fn] = [p[0] for p in pairs]
                rb_kw[fn] = [p[1] for p in pairs]
    return cls(**dds_kw), rcls(**rb_kw)
