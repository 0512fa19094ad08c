"""The capture -> inference ring: drop-oldest, never blocks the producer, counts conserved,
order kept, never more than `depth` held; checked single-threaded and under real concurrency."""

import itertools
import threading

import pytest

from teleop.realtime.errors import InvalidRealtimeOption
from teleop.realtime.mailbox import Mailbox
from teleop.realtime.ring import FrameRing


def test_fifo_then_drop_oldest_with_exact_counts():
    ring = FrameRing(8)
    for i in range(5):
        ring.push(i)
    assert ring.queued == 5 and ring.dropped == 0
    assert [ring.pop(), ring.pop()] == [0, 1]
    for i in range(5, 20):  # 3 queued + 15 pushed = 18 > 8: the 10 oldest are overwritten
        ring.push(i)
    assert ring.queued == 8
    assert ring.dropped == 10
    assert ring.pop_all() == list(range(12, 20))
    assert ring.pop() is None
    assert (ring.produced, ring.delivered, ring.dropped, ring.queued) == (20, 10, 10, 0)


def test_depth_one_keeps_only_the_newest():
    ring = FrameRing(1)
    for i in range(4):
        ring.push(i)
    assert ring.pop_all() == [3]
    assert ring.dropped == 3


@pytest.mark.parametrize("depth", [0, -1, 2.5, True, "8", 5000])
def test_bad_depth_is_a_named_error(depth):
    with pytest.raises(InvalidRealtimeOption, match="ring depth"):
        FrameRing(depth)


def test_producer_never_blocks_while_the_consumer_holds_off():
    """A consumer that does not read at all cannot stop the producer: it pushes 10,000 items
    on its own thread and finishes; only the newest `depth` are kept."""
    ring = FrameRing(8)
    done = threading.Event()

    def produce():
        for i in range(10_000):
            ring.push(i)
        done.set()

    t = threading.Thread(target=produce)
    t.start()
    assert done.wait(60.0), "the producer blocked"
    t.join()
    assert ring.queued == 8
    assert ring.pop_all() == list(range(9_992, 10_000))
    assert ring.delivered + ring.dropped == ring.produced == 10_000


def test_under_concurrency_order_is_kept_counts_conserved_and_depth_bounded():
    """A producer and a consumer thread, 200,000 items. The consumer pauses now and then (on
    events the producer sets, so some items are certainly dropped whatever the machine's
    speed). Delivered items come in increasing order without duplicates; delivered + dropped
    = produced once drained; `queued` never exceeds the depth."""
    n, depth = 200_000, 8
    ring = FrameRing(depth)
    got: list[int] = []
    max_queued = [0]
    pushed_past_pause = threading.Event()
    finished = threading.Event()

    def produce():
        for i in range(n):
            ring.push(i)
            if i == n // 2:
                pushed_past_pause.set()  # the consumer waits for this: >= depth items pile up
        finished.set()

    def consume():
        paused = False
        while True:
            item = ring.pop()
            if item is None:
                if finished.is_set() and ring.queued == 0:
                    return
                ring.wait(0.01)
                continue
            got.append(item)
            max_queued[0] = max(max_queued[0], ring.queued)
            if not paused and item >= n // 4:
                paused = True
                pushed_past_pause.wait(60.0)

    producer = threading.Thread(target=produce)
    consumer = threading.Thread(target=consume)
    consumer.start()
    producer.start()
    producer.join(120.0)
    consumer.join(120.0)
    assert not producer.is_alive() and not consumer.is_alive()
    assert all(a < b for a, b in itertools.pairwise(got)), "order broken or duplicated"
    assert ring.produced == n
    assert len(got) == ring.delivered
    assert ring.delivered + ring.dropped == n
    assert ring.dropped > 0  # the pause made certain of it
    assert got[-1] == n - 1  # the newest item is never lost
    assert max_queued[0] <= depth
    assert sum(s is not None for s in ring._slots) <= depth  # nothing held beyond the slots


def test_wait_wakes_on_push_and_times_out_when_empty():
    ring = FrameRing(8)
    assert ring.wait(0.01) is False
    woke = threading.Event()

    def consumer():
        if ring.wait(30.0):
            woke.set()

    t = threading.Thread(target=consumer)
    t.start()
    ring.push("frame")
    t.join(30.0)
    assert woke.is_set()
    assert ring.pop() == "frame"


def test_mailbox_holds_the_latest_value_with_its_sequence():
    box: Mailbox[str] = Mailbox()
    assert box.read() == (0, None)
    assert box.publish("a") == 1
    assert box.publish("b") == 2
    assert box.read() == (2, "b")
