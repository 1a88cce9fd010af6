"""The telemetry queue: FIFO order across single and batch puts, drain, queue.Queue's get/get_nowait semantics."""
from __future__ import annotations

import queue
import threading
import time

import pytest

from softgrip.frame_queue import BatchQueue


def test_order_across_put_extend_and_drain():
    q = BatchQueue()
    q.put(1)
    q.extend([2, 3])
    q.extend([])
    q.put(4)
    assert q.qsize() == 4 and not q.empty()
    assert q.get_nowait() == 1
    assert q.drain() == [2, 3, 4]
    assert q.empty() and q.drain() == []


def test_get_times_out_and_wakes_on_extend():
    q = BatchQueue()
    t0 = time.monotonic()
    with pytest.raises(queue.Empty):
        q.get(timeout=0.05)
    assert time.monotonic() - t0 >= 0.04
    with pytest.raises(queue.Empty):
        q.get_nowait()
    threading.Timer(0.05, q.extend, args=([7, 8],)).start()
    assert q.get(timeout=5) == 7
    assert q.get(timeout=5) == 8
