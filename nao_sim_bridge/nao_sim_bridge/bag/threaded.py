"""A :class:`BagWriter` driven from a background thread.

The recorder's callbacks only append ``(topic, data, time)`` to a deque
(constant time, no compression); a writer thread, at a lower scheduling
priority (``nice``), adds the messages to the MCAP chunk, compresses and
writes it. So chunk compression never stalls the thread that takes messages
from the middleware, and under CPU contention the middleware's receive
threads win over compression: the queue grows and drains later instead of
samples being lost in transport.
"""
from __future__ import annotations

import collections
import os
import threading
from typing import Dict, Iterable, Mapping, Optional

from .errors import BagError
from .writer import BagWriter


class ThreadedBagWriter:
    """Same calls as :class:`BagWriter` (``add_topic``, ``write``, ``close``), queued.

    :param writer: the BagWriter that the thread drives.
    :param nice: niceness increment of the writer thread (Linux, per thread).
    :param idle_wait_s: how long the thread sleeps when the queue is empty.
    """

    def __init__(self, writer: BagWriter, nice: int = 0, idle_wait_s: float = 0.01,
                 max_queued: int = 0):
        """``max_queued`` > 0 bounds the queue: a message that arrives when that many wait is
        dropped and counted (:attr:`dropped`), so a writer that cannot keep up (a slow disk)
        cannot eat the machine's memory."""
        self.writer = writer
        self.path = writer.path
        self._nice = int(nice)
        self._idle = float(idle_wait_s)
        self._queue: collections.deque = collections.deque()
        self._wake = threading.Event()
        self._stop = False
        self._error: Optional[BaseException] = None
        self._topics: Dict[str, str] = {}
        self.queued_max = 0
        self.max_queued = int(max_queued)
        self.dropped = 0
        self._thread = threading.Thread(target=self._run, name="bag-writer", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------- producer
    def add_topic(self, name: str, type_string: str,
                  offered_qos_profiles: Iterable[Mapping[str, object]] = ()) -> None:
        """Checks the type at once (BagError / ValueError here), writes it in order."""
        from . import msgdefs
        msgdefs.split_type(type_string)
        msgdefs.message_definition(type_string)
        self._topics[name] = type_string
        self._queue.append((None, name, type_string, list(offered_qos_profiles)))
        self._wake.set()

    def write(self, topic: str, data: bytes, log_time_ns: int) -> None:
        if self.max_queued and len(self._queue) >= self.max_queued:
            self.dropped += 1
            return
        self._queue.append((topic, data, log_time_ns))

    @property
    def error(self) -> Optional[BaseException]:
        """The exception that stopped the writer thread, if any (the bag is then not growing)."""
        return self._error

    @property
    def topics(self) -> Dict[str, str]:
        return dict(self._topics)

    def count(self, topic: str) -> int:
        return self.writer.count(topic)

    @property
    def message_count(self) -> int:
        return self.writer.message_count

    # ------------------------------------------------------------- consumer
    def _run(self):
        if self._nice:
            try:
                os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), self._nice)
            except (OSError, AttributeError):
                pass  # not Linux: same priority, still off the callback thread
        q, w = self._queue, self.writer
        try:
            while True:
                if not q:
                    if self._stop:
                        break
                    w.flush_if_old()
                    self._wake.wait(self._idle)
                    self._wake.clear()
                    continue
                n = len(q)
                if n > self.queued_max:
                    self.queued_max = n
                for _ in range(n):
                    item = q.popleft()
                    if item[0] is None:
                        w.add_topic(item[1], item[2], item[3])
                    else:
                        w.write(item[0], item[1], item[2])
        except BaseException as exc:  # noqa: BLE001 - handed to close()
            self._error = exc

    def close(self) -> None:
        """Write what is queued, then close the bag (summary + metadata.yaml)."""
        self._stop = True
        self._wake.set()
        self._thread.join()
        self.writer.close()
        if self._error is not None:
            raise BagError(f"bag writer thread of '{self.path}' failed: {self._error}")
