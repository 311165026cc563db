"""Progress of long commands : one entry point, ``bar()``.

``bar(total, desc, unit="run", quiet=False)`` returns a context manager with
``.update(n)``, ``.set_postfix_str(s)`` and ``.close()``, writing to stderr:

- on a terminal, a tqdm bar (count, rate, ETA), redrawn in place;
- otherwise (a log file, a pipe, CI), plain lines, one every ``interval``
  seconds and a last one at the end, never a carriage return;
- with ``quiet=True`` nothing at all.

Nothing is shown for a task that ends within ``delay`` seconds (default 2 s),
so quick commands print exactly what they printed before and a one-line error
stays one line.  ``total`` may be a float (e.g. simulated seconds).

    with progress.bar(40, "montecarlo") as b:
        for ...:
            b.update(1); b.set_postfix_str("converged 9")
"""
from __future__ import annotations

import contextlib
import math
import sys
import threading
import time

from tqdm import tqdm

__all__ = ["DELAY", "INTERVAL", "POLL", "bar", "poll", "rows_to_bar"]

DELAY = 2.0       # s: show nothing for tasks shorter than this
INTERVAL = 10.0   # s: plain-line period when stderr is not a terminal
POLL = 0.5        # s: how often poll() reads the work done by a long C call


def _isatty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def _fmt_n(n) -> str:
    return f"{n:d}" if isinstance(n, int) else f"{n:.4g}"


class _Null:
    """quiet=True: the same interface, no output."""

    n = 0

    def update(self, n=1):
        self.n += n

    def set_postfix_str(self, s="", refresh=True):
        pass

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class _Lines(_Null):
    """Periodic plain lines ``desc: n/total unit (p%), rate, elapsed, ETA[, postfix]``."""

    def __init__(self, total, desc, unit, stream, delay, interval):
        self.total, self.desc, self.unit, self.stream = total, desc, unit, stream
        self.delay, self.interval = delay, interval
        self.n, self.postfix, self.shown, self.closed = 0, "", False, False
        self.t0 = time.monotonic()
        self.last = None

    def line(self) -> str:
        el = time.monotonic() - self.t0
        rate = self.n / el if el > 0 else 0.0
        parts = [f"{self.desc}: {_fmt_n(self.n)}" + (f"/{_fmt_n(self.total)}" if self.total else "") + f" {self.unit}"]
        if self.total:
            parts[0] += f" ({100.0 * self.n / self.total:.0f}%)"
        parts.append(f"{rate:.3g} {self.unit}/s")
        parts.append(f"elapsed {tqdm.format_interval(el)}")
        if self.total and rate > 0 and self.n < self.total:
            parts.append(f"ETA {tqdm.format_interval(math.ceil((self.total - self.n) / rate))}")
        if self.postfix:
            parts.append(self.postfix)
        return ", ".join(parts)

    def _emit(self):
        self.stream.write(self.line() + "\n")
        self.stream.flush()
        self.shown, self.last = True, time.monotonic()

    def update(self, n=1):
        self.n += n
        now = time.monotonic()
        if now - self.t0 < self.delay:
            return
        if self.last is None or now - self.last >= self.interval:
            self._emit()

    def set_postfix_str(self, s="", refresh=True):
        self.postfix = str(s)

    def close(self):
        if self.closed:
            return
        self.closed = True
        # a last line only if the task was long enough to show any
        if self.shown or time.monotonic() - self.t0 >= self.delay:
            self._emit()


def bar(total, desc, unit="run", quiet=False, *, stream=None, delay=None, interval=None):
    """A progress indicator for ``total`` units of work (see the module docstring).

    stream   default sys.stderr; a terminal gets a tqdm bar, anything else plain lines.
    delay    seconds before anything is shown (default DELAY); interval: seconds between
             plain lines (default INTERVAL).
    """
    delay = DELAY if delay is None else delay
    interval = INTERVAL if interval is None else interval
    if quiet:
        return _Null()
    stream = sys.stderr if stream is None else stream
    if not _isatty(stream):
        return _Lines(total, desc, unit, stream, delay, interval)
    fmt = None
    if isinstance(total, float):
        fmt = "{desc}: {percentage:3.0f}%|{bar}| {n:.4g}/{total:.4g} " + unit + " [{elapsed}<{remaining}{postfix}]"
    return tqdm(total=total, desc=desc, unit=unit, file=stream, delay=delay, bar_format=fmt,
                dynamic_ncols=True, leave=True)


@contextlib.contextmanager
def poll(read, update, interval: float | None = None):
    """Report the progress of one long C call from another thread: every ``interval``
    seconds (default POLL), and once more at the end, ``update(read())``, where ``read()`` returns the
    work done so far (a counter the C code writes, e.g. the native driver's row count).
    ``update`` must be monotone-safe (it gets the running total, not an increment)."""
    done = threading.Event()
    interval = POLL if interval is None else interval

    def run():
        while not done.wait(interval):
            update(read())
    t = threading.Thread(target=run, daemon=True, name="tpv-sym-progress")
    t.start()
    try:
        yield
    finally:
        done.set()
        t.join()
        update(read())


def rows_to_bar(bar, dt: float):
    """An ``update`` for poll(): the running count of output rows (row 0 = the initial
    state) shown on ``bar`` as simulated seconds."""
    shown = [0]

    def update(rows):
        n = max(int(rows) - 1, 0)
        if n > shown[0]:
            bar.update((n - shown[0]) * dt)
            shown[0] = n
    return update
