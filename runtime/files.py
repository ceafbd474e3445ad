"""Files written whole or not at all: every file the runtime writes goes through :func:`atomic_path`.

It writes to a hidden temporary file beside the final one, flushed to disk and renamed over it only
when complete: a process killed while writing leaves the earlier file (or none) under the final
name, never half of the new one.  Used by the result files (:mod:`rotorgen.runtime.present.results`),
the sweep's index and the compile cache, so it sits below all of them.
"""

import glob
import os
import secrets
from contextlib import contextmanager, suppress
from pathlib import Path


@contextmanager
def atomic_path(path):
    """A temporary path beside ``path`` to write a file to, renamed onto ``path`` once it is complete.

    ``with atomic_path("out/transient.nc") as partial: write(partial)``: on leaving the block the file
    at ``partial`` (a hidden ``.transient.nc.<pid>.<random>.tmp`` in the same folder, so that the
    rename stays within one file system) is flushed to disk and renamed over ``path`` in one step
    (``os.replace``); on any exception, Ctrl-C included, it is removed and ``path`` keeps its earlier
    content.  Temporary files of ``path`` that killed processes left behind are removed on success.

    Parameters
    ----------
    path : str or Path
        the final name of the file; its folder must exist.

    Yields
    ------
    Path
        where to write the file (the writer creates it).
    """
    path = Path(path)
    partial = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        yield partial
        _sync(partial)
        os.replace(partial, path)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    _remove_stale(path)


def _sync(path):
    """Flush ``path``'s content to the disk: renamed before that, a crash of the machine could leave it empty."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _remove_stale(path):
    """Remove the temporary files of ``path`` (see :func:`atomic_path`) whose writing process is gone."""
    for partial in path.parent.glob(f".{glob.escape(path.name)}.*.tmp"):
        pid = partial.name[len(path.name) + 2:].split(".")[0]
        if pid.isdigit() and not _running(int(pid)):
            with suppress(OSError):  # tidying up; the file written is complete whether or not this succeeds
                partial.unlink(missing_ok=True)


def _running(pid):
    """Whether process ``pid`` exists (where that cannot be told harmlessly, as on Windows: True, keeping its files)."""
    if os.name != "posix":
        return True
    try:
        os.kill(pid, 0)  # signal 0: sends nothing, only checks
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        pass
    return True


def write_text(path, text):
    """Write ``text`` (UTF-8) to ``path`` through :func:`atomic_path`.

    Parameters
    ----------
    path : str or Path
        its folder must exist.
    text : str
    """
    with atomic_path(path) as partial:
        partial.write_text(text, encoding="utf-8")
