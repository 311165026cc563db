"""Signals of the command line: SIGINT, SIGTERM, SIGHUP and SIGXCPU end a command cleanly.

``install()`` (called by cli.main before it imports anything heavy) makes the first
SIGINT raise KeyboardInterrupt and the first SIGTERM, SIGHUP (a closed terminal, an ssh
connection that drops) or SIGXCPU (the soft CPU-time limit, ``ulimit -t``) raise
``Terminated`` (a KeyboardInterrupt, so every ``except KeyboardInterrupt`` that keeps
finished results handles them all); the command then writes what it has, says it was
interrupted (``report``), and exits 130 (SIGINT), 143 (SIGTERM), 129 (SIGHUP) or 152
(SIGXCPU).
A second signal ends the process at once (os._exit, exit
128 + signal number) without waiting for anything, even inside a long C call (a
thread watches the signal wakeup pipe); worker processes watch their parent and end
with it (studies/batch.py).

Compiled loops that run long inside one C call (native_driver.c, sampled_driver.c) read
the flag of ``c_call()``, a C int the watcher thread sets to the signal number as the
first signal arrives (the main thread's handler cannot run until the call returns): they
stop at the next output step or sample and return what they computed, and
``raise_pending()`` then raises the signal's exception at that known point, so the partial
run is kept.  In library use (no install()) c_call() does the same for Ctrl-C while the
call runs, if Python's default SIGINT handler is in place.
"""
from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
import threading
import time

from .errors import Terminated

__all__ = ["Terminated", "EXIT_SIGINT", "EXIT_SIGTERM", "INHERITED_IGNORED", "install", "received", "check", "c_call", "raise_pending",
           "run_driver", "exit_code", "name", "report", "guard"]

EXIT_SIGINT, EXIT_SIGTERM = 128 + signal.SIGINT, 128 + signal.SIGTERM   # 130, 143


# the signals that end a command cleanly: SIGHUP and SIGXCPU as SIGTERM (where the platform has them)
SIGNALS = (signal.SIGINT, signal.SIGTERM) + tuple(getattr(signal, s) for s in ("SIGHUP", "SIGXCPU")
                                                  if hasattr(signal, s))


# SIGHUP when the process was started with it ignored (nohup): install() leaves it ignored.  An
# ignored SIGINT (a job a script starts in the background inherits one) is handled all the same,
# so that the interruption a caller sends (a test, a supervisor's kill -INT) still ends the command.
INHERITED_IGNORED = frozenset(s for s in SIGNALS
                              if s == getattr(signal, "SIGHUP", None) and signal.getsignal(s) == signal.SIG_IGN)


def _exception(signum: int) -> KeyboardInterrupt:
    return KeyboardInterrupt() if signum == signal.SIGINT else Terminated(signum)


_received: list[int] = []
_stop = ctypes.c_int(0)     # the first signal's number once it arrives (c_call() under install())


def _handler(signum, frame):
    _received.append(signum)
    if not _stop.value:
        _stop.value = signum
    if len(_received) > 1:
        os.write(2, f"\ntpv-sym: second signal ({signal.Signals(signum).name}), exiting now\n".encode())
        os._exit(128 + signum)
    raise _exception(signum)


_watch = {"fd": None, "seen": 0}


def _signal_numbers(fd: int):
    """The signal numbers written to the wakeup pipe ``fd``, as they arrive (until it closes)."""
    while True:
        try:
            data = os.read(fd, 64)
        except OSError:
            return
        if not data:
            return
        yield from data


def _watcher(fd: int) -> None:
    """Count SIGINT/SIGTERM from the wakeup pipe.  Python runs signal handlers only in the
    main thread between bytecodes, so during a long C call (the native CVODES driver, a
    ctypes call that releases the GIL) even the second signal would wait for the call to
    return; this thread sees it at once and ends the process."""
    for signum in _signal_numbers(fd):
        if signum in SIGNALS:
            _watch["seen"] += 1
            if _watch["seen"] == 1:
                _stop.value = signum     # read by a compiled loop the main thread is in
            if _watch["seen"] > 1:
                os.write(2, f"\ntpv-sym: second signal ({signal.Signals(signum).name}), exiting now\n".encode())
                os._exit(128 + signum)


def install() -> None:
    """Handle SIGINT, SIGTERM, SIGHUP and SIGXCPU as described above (main thread only), except a
    SIGHUP the process was started with ignored (INHERITED_IGNORED: `nohup tpv-sym ...` keeps
    running when the terminal closes)."""
    _received.clear()
    _watch["seen"] = 0
    _stop.value = 0
    for s in SIGNALS:
        if s not in INHERITED_IGNORED:
            signal.signal(s, _handler)
    if _watch["fd"] is None:
        try:
            r, w = os.pipe()
            os.set_blocking(w, False)
            signal.set_wakeup_fd(w, warn_on_full_buffer=False)
        except (OSError, ValueError):      # not the main thread, or no pipes: handlers alone
            return
        _watch["fd"] = w
        threading.Thread(target=_watcher, args=(r,), daemon=True, name="tpv-sym-signals").start()


def ignore() -> None:
    """Ignore SIGINT, SIGTERM and SIGHUP from now on (the command line, as it exits)."""
    for s in SIGNALS:
        signal.signal(s, signal.SIG_IGN)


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
        raise _exception(_received[0])
    for g in _guards:                  # a signal a guard deferred (also without install())
        if g.seen:
            raise _exception(g.seen[0])


_guards: list = []                     # the guards in effect, innermost last


_lib = {"w": None}
_lib_stop = ctypes.c_int(0)       # the flag of c_call() in library use (no install())


def _lib_watcher(fd: int) -> None:
    """Library use: set the flag of the running c_call() when SIGINT arrives (Python's
    default handler will raise KeyboardInterrupt as the call returns)."""
    for signum in _signal_numbers(fd):
        if signum == signal.SIGINT:
            _lib_stop.value = signal.SIGINT


def _effective(signum):
    """The handler of ``signum`` that a guard in effect stands in front of (else the installed one)."""
    h = signal.getsignal(signum)
    for g in reversed(_guards):
        if h == g._handler:
            h = g.prev.get(signum, h)
    return h


@contextlib.contextmanager
def c_call():
    """The stop flag for one long C call of the main thread (native_driver.c and
    sampled_driver.c take it as ``const volatile int *stop`` and read it at every output
    step or sample), nonzero once a signal that will raise KeyboardInterrupt has arrived:

    - under install() (the command line): the flag the watcher thread sets on the first
      SIGINT/SIGTERM;
    - in library use, with Python's default SIGINT handler and no other owner of the signal
      wakeup fd (asyncio has one): for the duration of the call the wakeup fd is a private
      pipe, whose thread sets the flag on SIGINT, so Ctrl-C stops the call there too;
    - otherwise (another SIGINT handler, not the main thread, a worker process that ignores
      SIGINT): a flag that stays 0, and the call runs to its end."""
    if _handler in (_effective(signal.SIGINT), _effective(signal.SIGTERM)):
        yield _stop
        return
    if (threading.current_thread() is not threading.main_thread()
            or _effective(signal.SIGINT) is not signal.default_int_handler):
        yield ctypes.c_int(0)
        return
    if _lib["w"] is None:
        try:
            r, w = os.pipe()
            os.set_blocking(w, False)
        except OSError:
            yield ctypes.c_int(0)
            return
        _lib["w"] = w
        threading.Thread(target=_lib_watcher, args=(r,), daemon=True, name="tpv-sym-c-call").start()
    _lib_stop.value = 0
    old = signal.set_wakeup_fd(_lib["w"], warn_on_full_buffer=False)
    if old != -1:                        # someone else's wakeup fd: leave it to them
        signal.set_wakeup_fd(old)
        yield ctypes.c_int(0)
        return
    try:
        yield _lib_stop
    finally:
        signal.set_wakeup_fd(-1)


def raise_pending(flag: ctypes.c_int, timeout: float = 1.0) -> None:
    """After a compiled loop stopped on the ``flag`` of c_call(): raise the signal's
    exception here.  The main thread's handler is pending as the call returns; it runs (and
    raises) in the sleeps below, within microseconds.  If it has already run and its
    exception was lost, or it does not run within ``timeout`` seconds, the exception is
    raised from the flag."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        check()
        time.sleep(0.002)
    raise _exception(flag.value)


@contextlib.contextmanager
def finishing():
    """The write of a finished result: a first SIGINT/SIGTERM/SIGHUP arriving in the block
    waits for it to end (the files are then whole and consistent) and is raised after it.
    A second signal still ends the process at once."""
    with guard() as g:
        yield
    g.check()


def run_driver(fn, args, interrupted_code: int):
    """Call a compiled driver ``fn(*args, &stop)`` whose last argument is the flag of c_call()
    (native_driver.c, sampled_driver.c).  Returns (code, None), or (0, the KeyboardInterrupt /
    Terminated) when a signal arrived during the call: the driver then stopped at an output
    step or sample (its code ``interrupted_code``) with the rows so far, which the caller
    keeps and hands on with the exception."""
    with c_call() as stop:
        try:
            code = fn(*args, ctypes.byref(stop))
            if code == interrupted_code:
                raise_pending(stop)
        except KeyboardInterrupt as e:       # a signal during the call: raised as it returns
            return 0, e
    return code, None


def exit_code(exc: BaseException | None = None) -> int:
    """130 for SIGINT (or a KeyboardInterrupt raised otherwise), 143 for SIGTERM, 129 for SIGHUP,
    152 for SIGXCPU."""
    if isinstance(exc, Terminated):
        return 128 + exc.signum
    first = received()
    return 128 + first if first in SIGNALS else EXIT_SIGINT


def name(code: int) -> str:
    try:
        return signal.Signals(code - 128).name
    except ValueError:
        return "SIGINT"


def report(exc: BaseException | None = None) -> int:
    """The command line's one line for an interruption, on stderr; returns its exit code."""
    code = exit_code(exc)
    print(f"tpv-sym: interrupted ({name(code)})", file=sys.stderr)
    return code


class guard:
    """Context manager for loops that call CasADi: a KeyboardInterrupt raised where the
    signal lands is not safe there.  Raised inside a CasADi integrator (which polls for
    signals) it becomes a solver failure ("rhs failed: KeyboardInterrupt"); raised inside
    CasADi's conversion of a matrix to NumPy it becomes "SystemError: DM.__array__ returned
    a result with an exception set" (an internal error, exit 70).  Inside
    ``with guard() as g`` the first SIGINT/SIGTERM therefore raises nothing where it
    arrives: it is recorded (as install()'s handler would record it), and ``g.check()``
    raises KeyboardInterrupt / Terminated at the loop boundary.  A second signal is not
    deferred: under install() it exits at once, with Python's default handler it raises.
    A handler of someone else is called as it is.  The module's check() also raises for a
    signal a guard in effect deferred, so code inside the guard (callbacks of a library that
    must not be interrupted in the middle, as Optuna's bookkeeping in tune) checks with it.
    Main thread only (elsewhere a no-op)."""

    def __init__(self):
        self.seen: list[int] = []
        self.prev: dict = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for s in SIGNALS:
                prev = signal.getsignal(s)
                if callable(prev):
                    self.prev[s] = prev
                    signal.signal(s, self._handler)
            _guards.append(self)
        return self

    def _handler(self, signum, frame):
        prev = self.prev[signum]
        self.seen.append(signum)
        if len(self.seen) > 1 or prev not in (_handler, signal.default_int_handler):
            prev(signum, frame)
        elif prev is _handler:           # record it as install()'s handler does, raise at check()
            _received.append(signum)
            if not _stop.value:
                _stop.value = signum

    def check(self) -> None:
        """Raise if a signal arrived in this guard (or one check() would raise for)."""
        if self.seen:
            raise _exception(self.seen[0])
        check()

    def __exit__(self, *exc):
        for s, prev in self.prev.items():
            signal.signal(s, prev)
        if self in _guards:
            _guards.remove(self)
        return False
