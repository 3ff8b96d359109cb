"""Helpers every node runs with (dcm_walking/messages/common.py): StatusRate, when a node publishes
its /diagnostics status (every N ticks, on the statistics ticks, and at once on a change), and
the start-up objects frozen out of the garbage collector."""
import pytest

from dcm_walking.messages.common import StatusRate


def test_every_n_ticks_and_on_the_statistics_ticks():
    s = StatusRate(10, 25)
    due = [k for k in range(0, 60) if s.due(k, ('running', 0))]
    # tick 0 is a change (nothing published before), then every 10 and every 25
    assert due == [0, 10, 20, 25, 30, 40, 50]
    assert [k for k in range(60) if s.full(k)] == [0, 25, 50]


def test_a_change_is_published_on_its_tick_and_only_once():
    s = StatusRate(10, 50)
    watched = {k: ('running', 0) for k in range(40)}
    for k in range(13, 40):
        watched[k] = ('running', 1)          # a counter steps at 13
    for k in range(27, 40):
        watched[k] = ('fallen', 1)           # the state changes at 27
    due = [k for k in range(40) if s.due(k, watched[k])]
    assert due == [0, 10, 13, 20, 27, 30]


def test_every_one_is_every_tick():
    s = StatusRate(1, 50)
    assert all(s.due(k, ()) for k in range(100))


@pytest.mark.parametrize('every, full', [(0, 50), (10, 0), (-1, 50)])
def test_bad_values_are_refused(every, full):
    with pytest.raises(ValueError, match='status_every_ticks'):
        StatusRate(every, full)


def test_the_startup_objects_are_frozen_out_of_the_collector():
    """run_main freezes what a node's start-up made: a full collection no longer scans it."""
    import gc
    from dcm_walking.messages.common import freeze_startup_objects
    keep = [{'i': i} for i in range(20000)]           # long-lived containers, as a node's model
    try:
        freeze_startup_objects()
        assert gc.get_freeze_count() >= len(keep)
        tracked = len(gc.get_objects())
        assert tracked < gc.get_freeze_count()        # the collector now sees the few made since
    finally:
        gc.unfreeze()


class _FakePublisher:
    """A writer whose matched-reader count rises by one per get_subscription_count() call after
    `lag` calls (discovery running in its own threads)."""

    def __init__(self, lag: int):
        self.calls, self.lag, self.sent = 0, lag, []

    def get_subscription_count(self) -> int:
        self.calls += 1
        return max(0, self.calls - self.lag)

    def publish(self, msg):
        self.sent.append((msg, self.get_subscription_count()))


class _FakeNode:
    def get_logger(self):
        raise AssertionError('no warning expected')


def test_first_publish_waits_for_its_readers_and_only_the_first(monkeypatch):
    from dcm_walking import ros
    from dcm_walking.messages.common import FirstWaitPublisher
    monkeypatch.setattr(ros, 'ok', lambda: True)
    fp = _FakePublisher(lag=3)
    p = FirstWaitPublisher(_FakeNode(), fp, 2, 5.0, '/diagnostics')
    p.publish('tick 0')
    assert fp.sent[0][0] == 'tick 0' and fp.sent[0][1] >= 2      # sent only once 2 readers matched
    calls = fp.calls
    p.publish('tick 1')
    assert fp.calls == calls + 1                                  # no wait the second time
    none = _FakePublisher(lag=10 ** 6)
    FirstWaitPublisher(_FakeNode(), none, 0, 5.0, '/diagnostics').publish('x')   # n = 0: no wait
    assert none.calls == 1
    with pytest.raises(ValueError, match='/diagnostics'):
        FirstWaitPublisher(_FakeNode(), fp, -1, 5.0, '/diagnostics')
