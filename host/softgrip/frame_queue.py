"""A FIFO that one reader thread fills a batch at a time and consumers take from one item or all at once, with
queue.Queue's get/get_nowait/put/qsize (raising queue.Empty): the telemetry queue of a FrameLink."""
from __future__ import annotations

import collections
import queue
import threading
import time


class BatchQueue:
    """Unbounded FIFO with one lock round per batch put (extend) and per drain."""

    def __init__(self):
        self._items: collections.deque = collections.deque()
        self._ready = threading.Condition(threading.Lock())

    def put(self, item) -> None:
        """Appends one item."""
        with self._ready:
            self._items.append(item)
            self._ready.notify()

    def extend(self, items) -> None:
        """Appends the items, in order, waking the waiters once."""
        if items:
            with self._ready:
                self._items.extend(items)
                self._ready.notify_all()

    def get(self, block: bool = True, timeout: float | None = None):
        """The oldest item; waits up to timeout s (None: for ever) when empty, then raises queue.Empty."""
        with self._ready:
            if not block:
                if not self._items:
                    raise queue.Empty
                return self._items.popleft()
            deadline = None if timeout is None else time.monotonic() + timeout
            while not self._items:
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and left <= 0:
                    raise queue.Empty
                self._ready.wait(left)
            return self._items.popleft()

    def get_nowait(self):
        """The oldest item, or queue.Empty."""
        return self.get(block=False)

    def drain(self) -> list:
        """Every item, oldest first, leaving the queue empty."""
        with self._ready:
            items = list(self._items)
            self._items.clear()
        return items

    def qsize(self) -> int:
        """Items waiting."""
        return len(self._items)

    def empty(self) -> bool:
        """True when no item waits."""
        return not self._items
