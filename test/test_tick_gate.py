"""TickGate (dcm_walking/messages/reference.py): how lockstep stays deterministic. A tick is computed
only with all its inputs and, in lockstep, the reference scheduled for it (stamped with the last
replan tick <= t); a reference that does not come is waited for wait_timeout_s, then the newest
one is used and the timeout counted. Real time takes the newest complete tick at once."""
import time

import numpy as np

from dcm_walking.messages.reference import Reference, TickGate

MS = 1_000_000
REPLAN = 500 * MS


def _ref(t0_ns):
    z = np.zeros((3, 3))
    return Reference(t0_ns=t0_ns, dt_ns=10 * MS, names=['dcm'], pos={'dcm': z}, quat={'dcm': np.zeros((3, 4))},
                     lin={'dcm': z}, ang={'dcm': z}, acc={'dcm': z})


def _gate(lockstep=True, timeout=10.0):
    return TickGate(('js', 'wl'), REPLAN, lockstep, timeout)


def test_tick_waits_for_every_input_and_its_scheduled_reference():
    g = _gate()
    g.put('js', 0, 'q0')
    assert g.ready() == []                      # the wrench of t = 0 is missing
    g.put('wl', 0, 'w0')
    assert g.ready() == []                      # no reference yet
    r0 = _ref(0)
    g.put_reference(r0)
    [(t, inputs, ref)] = g.ready()
    assert (t, inputs, ref) == (0, {'js': 'q0', 'wl': 'w0'}, r0)
    assert g.ready() == []                      # computed once
    for k in range(1, 50):                      # between replans: the same reference
        g.put('js', k * 10 * MS, k)
        g.put('wl', k * 10 * MS, k)
        assert [x[0] for x in g.ready()] == [k * 10 * MS]
    g.put('js', REPLAN, 'q50')
    g.put('wl', REPLAN, 'w50')
    assert g.ready() == []                      # t = 0.5 s needs the reference stamped 0.5 s
    r1 = _ref(REPLAN)
    g.put_reference(r1)
    assert g.ready()[0][2] is r1
    assert g.reference_timeouts == 0


def test_old_or_duplicate_inputs_are_ignored():
    g = _gate()
    g.put_reference(_ref(0))
    for key in ('js', 'wl'):
        g.put(key, 10 * MS, 1)
    assert [x[0] for x in g.ready()] == [10 * MS]
    g.put('js', 10 * MS, 'again')               # a duplicate of a computed tick
    g.put('js', 0, 'late')                      # an older one
    assert g.pending == {} and g.ready() == []


def test_missing_reference_times_out_and_uses_the_newest():
    g = _gate(timeout=0.05)
    r0 = _ref(0)
    g.put_reference(r0)
    g.put('js', REPLAN, 1)
    g.put('wl', REPLAN, 1)
    assert g.ready() == []                      # starts waiting
    time.sleep(0.08)
    [(t, _, ref)] = g.ready()
    assert t == REPLAN and ref is r0 and g.reference_timeouts == 1


def test_realtime_takes_the_newest_complete_tick_and_drops_older_ones():
    g = _gate(lockstep=False)
    g.put_reference(_ref(0))
    for k in (1, 2, 3):
        g.put('js', k * 10 * MS, k)
        g.put('wl', k * 10 * MS, k)
    g.put('js', 40 * MS, 4)                     # incomplete
    [(t, inputs, _)] = g.ready()
    assert t == 30 * MS and inputs['js'] == 3
    assert sorted(g.pending) == [40 * MS]       # the older ticks are gone
    g.put('wl', 20 * MS, 'stale')               # older than the last computed: ignored
    assert sorted(g.pending) == [40 * MS]


def test_realtime_waits_for_the_first_reference_once():
    """Real time: before any reference came, a complete tick waits for the planner's first one
    (up to the timeout, once); after that, ticks never wait for references."""
    g = _gate(lockstep=False, timeout=0.05)
    g.put('js', 0, 0)
    g.put('wl', 0, 0)
    assert g.ready() == []                      # no reference yet: wait
    g.put_reference(_ref(0))
    [(t, _, ref)] = g.ready()
    assert t == 0 and ref.t0_ns == 0
    g.put('js', 10 * REPLAN, 1)                 # far past the reference: not waited for
    g.put('wl', 10 * REPLAN, 1)
    [(t, _, _)] = g.ready()
    assert t == 10 * REPLAN
    late = _gate(lockstep=False, timeout=0.05)  # the planner never answers: the timeout, once
    late.put('js', 0, 0)
    late.put('wl', 0, 0)
    assert late.ready() == []
    time.sleep(0.08)
    [(t, _, ref)] = late.ready()
    assert t == 0 and ref is None and late.reference_timeouts == 1
    late.put('js', 10 * MS, 1)
    late.put('wl', 10 * MS, 1)
    [(t, _, ref)] = late.ready()
    assert t == 10 * MS and ref is None


def test_reference_history_keeps_the_current_and_the_newest():
    g = _gate()
    for t0 in (0, REPLAN, 2 * REPLAN):
        g.put_reference(_ref(t0))
    assert [r.t0_ns for r in g.refs] == [REPLAN, 2 * REPLAN]
    ref, scheduled = g.reference_for(REPLAN + 10 * MS)
    assert ref.t0_ns == REPLAN and scheduled
    ref, scheduled = g.reference_for(3 * REPLAN)
    assert ref.t0_ns == 2 * REPLAN and not scheduled
