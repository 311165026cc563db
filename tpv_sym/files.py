"""Files: the one atomic-write helper, output-location checks, and the run files
trajectory.csv / params.json.

Every file tpv_sym writes (trajectory, params, summary, runs.csv, figures,
reports, generated C, the compile cache) goes through ``atomic_write`` /
``atomic_open`` / ``atomic_path``: the data go to a temporary file in the same
folder (``.<name>.<random>.tmp<suffix>``), are flushed and fsync'ed, and the
temporary file is renamed over the final name with ``os.replace``.  A reader, or
a run killed at any point, therefore sees either the previous complete file or
the new complete file under the final name, never a partial one.

A run killed with SIGKILL (nothing can clean up) leaves its hidden temporary
file behind.  The temporary name says whose it is:
``.<name>.tpv-<host>-<pid>-<random>.tmp<suffix>``, where ``<host>`` is 8 hex
digits of a hash of the host name and PID namespace, so a PID is only ever
compared with PIDs it can mean.  Before each write into a folder, the temporary
files there whose owner is of this host and namespace and no longer alive are
removed (``remove_stale_temporaries``); those of live processes, of other hosts
sharing the folder, or of unknown form are never touched.

Several files of one run are kept consistent by ordering: ``begin_run`` removes
the run's commit file (params.json for simulate, summary.json for montecarlo)
before any data are written, and that file is written last.  So a params.json
present beside trajectory.csv always describes it (and records its row count
and SHA-256); a folder without it holds an unfinished run.
"""
from __future__ import annotations

import contextlib
import csv
import hashlib
import json
import os
import re
import socket
import stat
import tempfile
from pathlib import Path

import numpy as np

from .layout import CSV_COLUMNS
from .errors import ParameterError

__all__ = ["remove_stale_temporaries", "atomic_path", "atomic_open", "atomic_write", "check_output_dir",
           "check_output_file", "save_figure", "begin_run", "sha256_file", "trajectory_table",
           "write_trajectory", "read_trajectory", "write_params", "read_runs"]


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_MODE = 0o666 & ~_umask()      # what open(path, "w") would have given the final file


def _host_tag() -> str:
    """8 hex digits naming this host and PID namespace (a PID means a process only there)."""
    try:
        ns = os.readlink("/proc/self/ns/pid")
    except OSError:
        ns = ""
    return hashlib.sha256(f"{socket.gethostname()}\0{ns}".encode()).hexdigest()[:8]


_HOST = _host_tag()
# the owner part of a temporary name: tpv-<host>-<pid>-, then mkstemp's random characters
_TEMP = re.compile(r"^\..*\.tpv-([0-9a-f]{8})-([0-9]+)-[A-Za-z0-9_]+\.tmp")


def _owner_prefix() -> str:
    return f"tpv-{_HOST}-{os.getpid()}-"      # the PID read at each write: forked workers differ


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:              # EPERM: it exists, as another user's process
        return True
    return True


def remove_stale_temporaries(folder) -> list[Path]:
    """Remove the temporary files that atomic writes of dead processes left in ``folder``
    (see the module docstring); return them.  Never raises: a folder that cannot be
    listed, or a file another process removes first, is skipped."""
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for e in entries:
        m = _TEMP.match(e.name) if e.name.startswith(".") else None
        if not m or m.group(1) != _HOST or _alive(int(m.group(2))):
            continue
        try:
            if e.is_file(follow_symlinks=False):
                os.unlink(e.path)
                removed.append(Path(e.path))
        except OSError:
            pass
    return removed


def _kind(mode: int) -> str | None:
    """What a file of ``mode`` (lstat) is, when it is not a regular file."""
    for test, name in ((stat.S_ISLNK, "a symbolic link"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISSOCK, "a socket"), (stat.S_ISDIR, "a directory")):
        if test(mode):
            return name
    return None if stat.S_ISREG(mode) else "not a regular file"


def special_file(path) -> str | None:
    """Why ``path`` must not be replaced by a write (None: absent or a regular file).  An
    atomic write renames a new regular file over the name: over /dev/null (as root), a
    symbolic link such as /dev/stdout, or a FIFO whose reader waits, that would replace
    the device, the link or the pipe, so tpv_sym writes only regular files."""
    try:
        mode = os.lstat(path).st_mode
    except OSError:
        return None
    kind = _kind(mode)
    return None if kind is None else (f"{kind}; tpv_sym writes only regular files (it replaces the file "
                                      "as a whole), give the path of a regular file")


def _refuse_special(path, parameter=None) -> None:
    why = special_file(path)
    if why:
        raise ParameterError(parameter or str(path), (f"{str(path)!r} is " if parameter else "is ") + why)


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path in the folder of ``path`` (same suffix, so writers that
    infer the format from it work); when the block ends without an exception it is
    fsync'ed and renamed to ``path``, otherwise it is removed."""
    path = Path(path)
    _refuse_special(path)               # never rename over a device, a link or a pipe
    remove_stale_temporaries(path.parent)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.{_owner_prefix()}",
                                   suffix=".tmp" + path.suffix)
    except OSError as e:
        raise OSError(e.errno, e.strerror, str(path)) from None
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        os.chmod(tmp, _MODE)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        _refuse_special(path)           # again: it may have appeared while the data were written
        os.replace(tmp, path)
    except OSError as e:                 # disk full, file too large, ...: name the final file
        if e.filename in (None, str(tmp)):
            raise OSError(e.errno, e.strerror, str(path)) from None
        raise
    finally:
        tmp.unlink(missing_ok=True)
    _fsync_dir(path.parent)


@contextlib.contextmanager
def atomic_open(path, mode: str = "w", **kwargs):
    """``open(path, mode)`` for writing, atomically (see ``atomic_path``)."""
    if not any(c in mode for c in "wx"):
        raise ValueError(f"atomic_open writes a new file: mode {mode!r}")
    with atomic_path(path) as tmp:
        with open(tmp, mode.replace("x", "w"), **kwargs) as fh:
            yield fh
            fh.flush()


def atomic_write(path, data) -> Path:
    """Write ``data`` (str or bytes) to ``path`` atomically; return the path."""
    path = Path(path)
    with atomic_open(path, "wb" if isinstance(data, (bytes, bytearray)) else "w") as fh:
        fh.write(data)
    return path


def _fsync_dir(folder) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _why_not_writable(folder: Path) -> str | None:
    """Why files cannot be created in the existing folder ``folder`` (None if they can).
    Probed by creating and removing a temporary file: permission bits do not stop
    root, a read-only mount or /proc do."""
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=f".tpv_sym_probe.{_owner_prefix()}", suffix=".tmp")
    except OSError as e:
        return f"is not writable ({e.strerror})"
    os.close(fd)
    os.unlink(probe)
    return None


def check_output_dir(path, parameter: str = "out", create: bool = True, files=()) -> Path:
    """Check, before any computation, that ``path`` is (or can be made) a writable
    folder, and that none of the ``files`` to be written in it is a directory; create it
    if ``create``.  Raises ParameterError naming ``parameter``; an empty path too (Path("") is the
    current folder: an unset shell variable would write there)."""
    if isinstance(path, str) and not path.strip():
        raise ParameterError(parameter, "is empty: give a folder ('.' for the current one)")
    path = Path(path)
    for name in files:
        if (path / name).is_dir():
            raise ParameterError(parameter, f"{str(path / name)!r} is a directory, so {name} cannot be written")
        _refuse_special(path / name, parameter)
    if path.exists() and not path.is_dir():
        raise ParameterError(parameter, f"{str(path)!r} exists and is not a directory")
    anc = path
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir():
        raise ParameterError(parameter, f"{str(path)!r} is under {str(anc)!r}, which is a file, not a directory")
    if not path.exists():
        if not create:
            raise ParameterError(parameter, f"directory {str(path)!r} does not exist")
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise ParameterError(parameter, f"cannot create directory {str(path)!r} ({e.strerror})") from None
    why = _why_not_writable(path)
    if why:
        raise ParameterError(parameter, f"directory {str(path)!r} {why}")
    return path


def check_output_file(path, parameter: str) -> Path:
    """Check, before any computation, that the file ``path`` can be written: its folder
    exists (it is not created: a typo should not make folders) and is writable, and
    ``path`` itself is not a directory (nor empty)."""
    if isinstance(path, str) and not path.strip():
        raise ParameterError(parameter, "is empty: give a file name")
    path = Path(path)
    if path.is_dir():
        raise ParameterError(parameter, f"{str(path)!r} is a directory, expected a file name")
    _refuse_special(path, parameter)
    folder = path.parent
    if not folder.exists():
        raise ParameterError(parameter, f"folder {str(folder)!r} of {str(path)!r} does not exist")
    if not folder.is_dir():
        raise ParameterError(parameter, f"{str(folder)!r} (folder of {str(path)!r}) is not a directory")
    why = _why_not_writable(folder)
    if why:
        raise ParameterError(parameter, f"folder {str(folder)!r} of {str(path)!r} {why}")
    return path


def save_figure(fig, path, **kwargs) -> Path:
    """``fig.savefig(path)`` atomically (the format follows the suffix of ``path``)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, **kwargs)
    return path


def begin_run(folder, commit_file: str) -> None:
    """Mark ``folder`` as holding an unfinished run: remove its commit file (written
    last by the run), so old metadata never sits beside new data."""
    Path(folder, commit_file).unlink(missing_ok=True)


def sha256_file(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def trajectory_table(result) -> np.ndarray:
    """The rows of trajectory.csv: t, x, xc, ref, F, T, Gamma, Q_d, omega_d."""
    s = result.signals
    table = np.column_stack([result.t, result.x, result.xc, result.ref, s["F"], s["T"],
                             s["Gamma"], s["Q_d"], s["omega_d"]])
    assert table.shape[1] == len(CSV_COLUMNS)
    return table


def write_trajectory(result, path) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp:
        np.savetxt(tmp, trajectory_table(result), delimiter=",", header=",".join(CSV_COLUMNS),
                   comments="", fmt="%.17g")
    return path


def read_trajectory(path) -> dict:
    """trajectory.csv as a dict column -> array."""
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: data[name] for name in data.dtype.names}


def write_params(result, path, trajectory=None) -> Path:
    """Every parameter, the initial state and the run settings, to reproduce the run.
    With ``trajectory`` (the path of the trajectory.csv just written), also its name,
    row count and SHA-256, so the pair can be checked for consistency."""
    path = Path(path)
    doc = {"params": result.params.to_dict(), "x0": result.x0.tolist(), "seed": result.seed,
           "t_final": result.t_final, "settings": result.settings,
           "status": result.status, "reason": result.reason}
    if result.params.derivation:
        doc["derivation"] = result.params.derivation
    if trajectory is not None:
        doc["trajectory"] = {"file": Path(trajectory).name, "rows": int(result.t.size),
                             "sha256": sha256_file(trajectory)}
    atomic_write(path, json.dumps(doc, indent=2) + "\n")
    return path


def read_runs(path) -> list[dict]:
    """The rows of a batch study's runs.csv, as dicts of strings."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))
