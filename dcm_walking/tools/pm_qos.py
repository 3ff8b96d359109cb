"""The kernel's CPU latency request (PM QoS, /dev/cpu_dma_latency), held for a run.

While a process keeps /dev/cpu_dma_latency open with a value written to it, the kernel's idle
governor keeps every CPU out of the idle states whose exit latency exceeds that many
microseconds; at 0 an idle CPU polls. That is what cyclictest and the real-time guides for
ros2_control do. Here the nodes wake on every message, about 20 times per 10 ms tick; on this
KVM guest (cpuidle driver haltpoll) each wake from halt costs a VM exit and entry, and the same
lockstep walk took 17-29 % more CPU per tick without the request (docs/performance.md). The cost
is an idle CPU spinning instead of halting: power and heat on a robot's computer, a busy vCPU
for the host. The request ends when the file is closed (or the process exits).
"""
from __future__ import annotations

import os
import struct

PATH = '/dev/cpu_dma_latency'


def parse(text: str):
    """--cpu-dma-latency: 'auto' (0 us where allowed), 'off', or microseconds 0-1000000."""
    if text in ('auto', 'off'):
        return text
    try:
        v = int(text)
    except ValueError:
        v = -1
    if not 0 <= v <= 1_000_000:
        raise ValueError('%r is not auto, off or an integer number of microseconds in 0-1000000' % text)
    return v


class CpuLatencyRequest:
    """Hold a CPU latency request of `us` microseconds until close()."""

    def __init__(self, us: int, path: str = PATH):
        self.us, self.path = int(us), path
        self._fd = os.open(path, os.O_WRONLY)     # OSError: no such file, or not allowed
        try:
            os.write(self._fd, struct.pack('i', self.us))
        except OSError:
            os.close(self._fd)
            raise

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


def hold(requested, path: str = PATH):
    """(the request or None, a line saying what was done). 'auto' holds 0 us where the file is
    writable and notes it where it is not; an explicit value that cannot be held raises
    ValueError; 'off' leaves the kernel's setting."""
    if requested == 'off':
        return None, None
    us = 0 if requested == 'auto' else int(requested)
    try:
        req = CpuLatencyRequest(us, path)
    except OSError as e:
        why = '%s: %s' % (path, e.strerror or e)
        if requested == 'auto':
            return None, ('note: --cpu-dma-latency auto: %s; idle CPUs may sleep deeply (more CPU per '
                          'tick, later wake-ups)' % why)
        raise ValueError('--cpu-dma-latency %d: %s (needs root or write access; --cpu-dma-latency off '
                         'runs without)' % (us, why)) from None
    return req, 'cpu idle: %s held at %d us while the run lasts' % (path, us)
