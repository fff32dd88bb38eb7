"""A one-message mailbox: the newest cloud waits, an older unprocessed one is dropped and counted.
The node never builds a queue, however slow inference is."""

from __future__ import annotations

import threading
import time


class LatestSlot:
    def __init__(self):
        self._item = None
        self._cond = threading.Condition()
        self.dropped = 0
        self.received = 0
        self.last_receipt: float | None = None  # time.monotonic() of the last put

    def put(self, item, received: float | None = None) -> None:
        with self._cond:
            if self._item is not None:
                self.dropped += 1
            self._item = (item, time.monotonic() if received is None else received)
            self.received += 1
            self.last_receipt = self._item[1]
            self._cond.notify()

    def take(self, timeout: float):
        """(item, receipt time) or None after `timeout` seconds."""
        with self._cond:
            if self._item is None:
                self._cond.wait(timeout)
            item, self._item = self._item, None
            return item
