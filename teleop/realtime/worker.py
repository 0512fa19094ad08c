"""The base of every real-time worker thread: a shared stop event and a captured failure.

A worker's `run()` loops until `stop` is set, sleeping until its next due time (never
spinning: a busy Python thread would starve physics and rendering of the GIL). An exception
escaping the loop is kept in `failure` with the worker's name and sets `stop`, so the run
ends cleanly with that cause instead of hanging or dying with a traceback in a thread.
`cpu_s` is the thread's own CPU time when it ended (time.thread_time).
"""

from __future__ import annotations

import threading
import time
import traceback
from typing import NamedTuple

__all__ = ["Failure", "Worker", "WorkerFault"]


class Failure(NamedTuple):
    worker: str
    cause: str  # a short machine-readable cause ("inference_failed", "device_lost", ...)
    detail: str  # one line: the exception's type and message
    traceback: str


class WorkerFault(Exception):
    """Raised inside a worker to end the run with a named cause (not a bug)."""

    def __init__(self, cause: str, detail: str) -> None:
        self.cause, self.detail = cause, detail
        super().__init__(f"{cause}: {detail}")


class Worker(threading.Thread):
    """A daemon thread running `loop()` until `stop` is set; failures end the run."""

    #: the cause reported when `loop()` raises something other than a WorkerFault
    failure_cause = "worker_failed"

    def __init__(self, name: str, stop: threading.Event) -> None:
        super().__init__(name=name, daemon=True)
        self.stop = stop
        self.failure: Failure | None = None
        self.cpu_s = 0.0
        self.started_s = 0.0

    def run(self) -> None:
        try:
            self.loop()
        except WorkerFault as exc:
            self.failure = Failure(self.name, exc.cause, exc.detail, "")
            self.stop.set()
        except BaseException as exc:  # anything else: keep it, end the run
            detail = f"{type(exc).__name__}: {exc}".splitlines()[0][:300]
            self.failure = Failure(self.name, self.failure_cause, detail, traceback.format_exc())
            self.stop.set()
        finally:
            self.cpu_s = time.thread_time()
            self.finish()

    def loop(self) -> None:  # pragma: no cover - every worker overrides it
        raise NotImplementedError

    def finish(self) -> None:
        """Called on the worker's thread when its loop ended (release thread-bound resources)."""
