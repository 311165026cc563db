"""Signals of the command line (issue #11): SIGINT and SIGTERM end a command cleanly.

``install()`` (called by cli.main) makes the first SIGINT raise KeyboardInterrupt
and the first SIGTERM raise ``Terminated`` (a KeyboardInterrupt, so every
``except KeyboardInterrupt`` that keeps finished results handles both); the
command then writes what it has, says it was interrupted, and exits 130 (SIGINT)
or 143 (SIGTERM).  A second signal ends the process at once (os._exit, exit
128 + signal number) without waiting for anything, even inside a long C call (a
thread watches the signal wakeup pipe); worker processes watch their parent and end
with it (batch.py).

Compiled loops that run long inside one C call (native_driver.c, sampled_driver.c) read
``stop_flag()``, a C int the watcher thread sets to the signal number as the first signal
arrives (the main thread's handler cannot run until the call returns): they stop at the
next output step or sample and return what they computed, and ``raise_pending()`` then
raises the signal's exception at that known point, so the partial run is kept.
"""
from __future__ import annotations

import ctypes
import os
import signal
import threading
import time

EXIT_SIGINT, EXIT_SIGTERM = 128 + signal.SIGINT, 128 + signal.SIGTERM   # 130, 143


class Terminated(KeyboardInterrupt):
    """Raised by the SIGTERM handler."""


_received: list[int] = []
_stop = ctypes.c_int(0)     # the first signal's number once it arrives (stop_flag())


def _handler(signum, frame):
    _received.append(signum)
    if not _stop.value:
        _stop.value = signum
    if len(_received) > 1:
        os.write(2, f"\ntpv-sym: second signal ({signal.Signals(signum).name}), exiting now\n".encode())
        os._exit(128 + signum)
    if signum == signal.SIGTERM:
        raise Terminated()
    raise KeyboardInterrupt()


_watch = {"fd": None, "seen": 0}


def _watcher(fd: int) -> None:
    """Count SIGINT/SIGTERM from the wakeup pipe.  Python runs signal handlers only in the
    main thread between bytecodes, so during a long C call (the native CVODES driver, a
    ctypes call that releases the GIL) even the second signal would wait for the call to
    return; this thread sees it at once and ends the process."""
    while True:
        try:
            data = os.read(fd, 64)
        except OSError:
            return
        if not data:
            return
        for signum in data:
            if signum in (signal.SIGINT, signal.SIGTERM):
                _watch["seen"] += 1
                if _watch["seen"] == 1:
                    _stop.value = signum     # read by a compiled loop the main thread is in
                if _watch["seen"] > 1:
                    os.write(2, f"\ntpv-sym: second signal ({signal.Signals(signum).name}), exiting now\n".encode())
                    os._exit(128 + signum)


def install() -> None:
    """Handle SIGINT and SIGTERM as described above (main thread only)."""
    _received.clear()
    _watch["seen"] = 0
    _stop.value = 0
    signal.signal(signal.SIGINT, _handler)
    signal.signal(signal.SIGTERM, _handler)
    if _watch["fd"] is None:
        try:
            r, w = os.pipe()
            os.set_blocking(w, False)
            signal.set_wakeup_fd(w, warn_on_full_buffer=False)
        except (OSError, ValueError):      # not the main thread, or no pipes: handlers alone
            return
        _watch["fd"] = w
        threading.Thread(target=_watcher, args=(r,), daemon=True, name="tpv-sym-signals").start()


def received() -> int | None:
    """The first signal received since install(), or None."""
    return _received[0] if _received else None


def check() -> None:
    """Raise KeyboardInterrupt / Terminated if a signal arrived since install().  The
    handler's own exception can be lost: raised inside a weakref or __del__ callback
    (SQLAlchemy's, during garbage collection), Python prints "Exception ignored" and goes
    on.  Loops that keep results call this at their boundaries so the signal still ends
    them."""
    if _received:
        raise Terminated() if _received[0] == signal.SIGTERM else KeyboardInterrupt()


def stop_flag() -> ctypes.c_int:
    """The C int a compiled loop passes as ``const volatile int *stop`` and reads at every
    output step or sample: 0, or the number of the first SIGINT/SIGTERM since install().
    Reset to 0 when this module's handlers are not installed (library use, a worker
    process, a test that restored the default handlers), so a stale flag never stops a run."""
    if signal.getsignal(signal.SIGINT) is not _handler and signal.getsignal(signal.SIGTERM) is not _handler:
        _stop.value = 0
    return _stop


def raise_pending(timeout: float = 1.0) -> None:
    """After a compiled loop stopped on ``stop_flag()``: raise the signal's exception here.
    The main thread's handler is pending as the call returns; it runs (and raises) in the
    sleeps below, within microseconds.  If it has already run and its exception was lost,
    or it does not run within ``timeout`` seconds, the exception is raised from the flag."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        check()
        time.sleep(0.002)
    raise Terminated() if _stop.value == signal.SIGTERM else KeyboardInterrupt()


def exit_code(exc: BaseException | None = None) -> int:
    """130 for SIGINT (or a KeyboardInterrupt raised otherwise), 143 for SIGTERM."""
    if isinstance(exc, Terminated) or received() == signal.SIGTERM:
        return EXIT_SIGTERM
    return EXIT_SIGINT


def name(code: int) -> str:
    return "SIGTERM" if code == EXIT_SIGTERM else "SIGINT"


class guard:
    """Context manager for code that runs inside CasADi: CasADi catches the
    KeyboardInterrupt a signal handler raises during a callback (printing
    "rhs failed: KeyboardInterrupt") and reports a solver failure instead, so the
    signal would be lost.  Inside ``with guard() as g``, SIGINT/SIGTERM are recorded
    (and passed on to the handler that was installed), and ``g.check()`` raises
    KeyboardInterrupt / Terminated if one arrived.  Main thread only (elsewhere a no-op)."""

    def __init__(self):
        self.seen: list[int] = []
        self.prev: dict = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                prev = signal.getsignal(s)
                if callable(prev):
                    self.prev[s] = prev
                    signal.signal(s, self._handler)
        return self

    def _handler(self, signum, frame):
        self.seen.append(signum)
        self.prev[signum](signum, frame)

    def check(self) -> None:
        if self.seen:
            raise Terminated() if self.seen[0] == signal.SIGTERM else KeyboardInterrupt()

    def __exit__(self, *exc):
        for s, prev in self.prev.items():
            signal.signal(s, prev)
        return False
