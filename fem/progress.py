"""Stage timing and a progress display for long stages.

``with timer.stage("solve"):`` records the wall time of the stage in
``timer.timings`` and, when a stream is given, prints the stage as it starts and
a tick every few seconds while it runs (from a daemon thread, so the numeric
work is not interrupted), so a long factorisation never looks like a hang.
"""

from __future__ import annotations

import sys
import threading
import time
from contextlib import contextmanager
from typing import IO


class Timer:
    def __init__(self, stream: IO[str] | None = None, tick_s: float = 3.0):
        self.timings: dict[str, float] = {}
        self.stream = stream
        self.tick_s = tick_s
        self._t0 = time.perf_counter()
        self._on_start: dict[str, list] = {}

    def on_stage(self, name: str, action) -> None:
        """Call ``action()`` once, as the next stage called ``name`` starts."""
        self._on_start.setdefault(name, []).append(action)

    def say(self, text: str) -> None:
        if self.stream is not None:
            print(f"[{time.perf_counter() - self._t0:7.1f} s] {text}", file=self.stream, flush=True)

    def warn(self, text: str) -> None:
        """A warning is printed even when progress is off (it must not go unseen)."""
        print(f"warning: {text}", file=self.stream or sys.stderr, flush=True)

    @contextmanager
    def stage(self, name: str, detail: str = ""):
        for action in self._on_start.pop(name, ()):
            action()
        start = time.perf_counter()
        self.say(f"{name}{': ' + detail if detail else ''} ...")
        done = threading.Event()

        def tick() -> None:
            while not done.wait(self.tick_s):
                self.say(f"  {name} still running ({time.perf_counter() - start:.0f} s)")

        th = None
        if self.stream is not None:
            th = threading.Thread(target=tick, daemon=True)
            th.start()
        try:
            yield
        finally:
            done.set()
            if th is not None:
                th.join()
            dt = time.perf_counter() - start
            self.timings[name] = self.timings.get(name, 0.0) + dt
            if dt > 0.5:
                self.say(f"  {name} done in {dt:.1f} s")


def null_timer() -> Timer:
    return Timer(None)
