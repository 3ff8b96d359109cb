"""Input validation shared by the nodes: finite values, sizes, known names.

Each check returns None when the input is good, else a one-line reason that names the topic and
field; the node logs it (rate-limited) and keeps its last good input.
"""
from __future__ import annotations

import math

import numpy as np


def finite(values, topic: str, field: str):
    a = np.asarray(values, dtype=float)
    if not np.isfinite(a).all():
        bad = int(np.flatnonzero(~np.isfinite(a.ravel()))[0])
        return '%s: %s has a non-finite value at index %d; message dropped' % (topic, field, bad)
    return None


def length(values, n: int, topic: str, field: str, allow_empty: bool = False):
    m = len(values)
    if m == n or (allow_empty and m == 0):
        return None
    return '%s: %s has %d entries, expected %d; message dropped' % (topic, field, m, n)


def known_names(names, known, topic: str, field: str = 'name'):
    known = set(known)
    for n in names:
        if n not in known:
            return '%s: unknown joint %r in %s; message dropped' % (topic, n, field)
    if len(set(names)) != len(names):
        return '%s: duplicate names in %s; message dropped' % (topic, field)
    return None


def vec3(v, topic: str, field: str):
    vals = (v.x, v.y, v.z)
    if not all(math.isfinite(x) for x in vals):
        return '%s: %s is not finite; message dropped' % (topic, field)
    return None


def first(*reasons):
    """The first non-None reason."""
    for r in reasons:
        if r is not None:
            return r
    return None
