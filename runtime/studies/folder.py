"""The results folder of a sweep: its header, its index of finished points and their point files.

``results_path`` is a folder; the sweep's one results file is its ``index.jsonl``:

- ``sweep.json``: the format, the runner's description (``run_one.describe()`` or its qualified
  name) and the number of tasks; a resume with a different runner is refused (:class:`SweepError`).
- ``index.jsonl``: one JSON line per finished point, appended (and flushed to disk) as it finishes:
  ``{"key", "params", "status": "done" | "failed", "values": {...}, "arrays": file or null,
  "error", "traceback", "wall_time_s", "worker"}``.  ``values`` holds the results that are not
  NumPy arrays; a later line for a key supersedes an earlier one.  Lines are strict JSON: a number
  that is not finite (NaN, ±inf) is written as ``null``, and :meth:`rotorgen.runtime.studies.sweep.SweepResult.values` reads
  ``null`` as NaN.
- ``points/<key>.npz``: the point's NumPy arrays, written to a temporary name and renamed before its
  index line, so the index never names a half-written file.

A damaged folder heals on resume: a line that is not a record (cut short when the process was
killed while writing it, ``null``, not an object, without one of :data:`RECORD_FIELDS`) and a
record whose point file is missing or does not load are ignored with a warning naming the line or
the file, and their points are run again.  A last line cut short is removed before anything is
appended, so that every new record stands on its own line.

The key of a point (:func:`task_key`) is the SHA-256 of its parameters as canonical JSON.

This process (the sweep's) is the folder's only writer; the workers return their records to it.
"""

import hashlib
import json
import os
import warnings
import zipfile
from pathlib import Path

import numpy as np

from rotorgen.runtime.errors import SweepError
from rotorgen.runtime.files import atomic_path, write_text
from rotorgen.runtime.present.results import strict_json

FORMAT = "rotorgen-sweep 1"


def task_key(params):
    """The SHA-256 (first 20 hex digits) of ``params`` as canonical JSON: the point's name in the folder.

    Parameters
    ----------
    params : dict
        one task's parameters (JSON values).

    Returns
    -------
    str
        20 hex digits.
    """
    return hashlib.sha256(json.dumps(params, sort_keys=True, separators=(",", ":")).encode()).hexdigest()[:20]


#: The fields of an index record that the sweep reads, and their JSON types.
RECORD_FIELDS = {"key": str, "params": dict, "status": str, "values": dict, "error": str, "traceback": str}


def read_index(path):
    """The finished points recorded in a results folder: the last valid line of a key wins.

    A line that is not a record (module docstring) and a record whose point file is missing or does not load
    are left out with a warning naming the line or the file; their points count as not run.

    Parameters
    ----------
    path : str or Path
        the results folder.

    Returns
    -------
    dict
        {key: record}, each record the JSON object of its index line.
    """
    index = Path(path) / "index.jsonl"
    records = {}
    if not index.exists():
        return records
    with open(index, encoding="utf-8", errors="replace") as lines:
        for number, line in enumerate(lines, 1):
            if not line.strip():
                continue  # no record, and no damage
            problem = _record_problem(line)
            if problem:
                warnings.warn(f"{index} line {number}: {problem}; ignored (a point it recorded is run again)", stacklevel=2)
                continue
            record = json.loads(line)
            records[record["key"]] = record
    for key, record in list(records.items()):
        problem = _arrays_problem(Path(path), record)
        if problem:
            warnings.warn(f"{index}: point {key}: {problem}; ignored (the point is run again)", stacklevel=2)
            del records[key]
    return records


def _record_problem(line):
    """What makes ``line`` of the index no record, or None where it is one."""
    try:
        record = json.loads(line)
    except json.JSONDecodeError:
        return f"not a JSON record ({_excerpt(line)}; cut short when a process was killed while writing it?)"
    if not isinstance(record, dict):
        return f"{_excerpt(line)} is not a record (a JSON object)"
    for name, kind in RECORD_FIELDS.items():
        if not isinstance(record.get(name), kind):
            return f"the record has no {name!r} ({kind.__name__})"
    if record["status"] not in ("done", "failed"):
        return f"status {record['status']!r}; allowed: 'done', 'failed'"
    if not (record.get("arrays") is None or isinstance(record["arrays"], str)):
        return f"arrays {record['arrays']!r}; allowed: a file name or null"
    return None


def _excerpt(line, n=60):
    line = line.rstrip("\n")
    return repr(line if len(line) <= n else line[:n] + "...")


def _arrays_problem(folder, record):
    """What is wrong with the point file a record names (missing, or it does not load), or None."""
    name = record.get("arrays")
    if name is None:
        return None
    path = folder / name
    if not path.is_file():
        return f"its point file {path} is missing"
    if not zipfile.is_zipfile(path):  # NumPy would try it as a pickle
        return f"its point file {path} is not a .npz (zip) file ({path.stat().st_size} bytes)"
    try:
        with np.load(path) as data:
            for array in data.files:
                data[array]
    except Exception as exc:  # a damaged file raises whatever its first bad byte leads to (zipfile, pickle, OS errors)
        return f"its point file {path} does not load ({type(exc).__name__}: {exc})"
    return None


class ResultsFolder:
    """The results folder of one sweep; this process is its only writer."""

    def __init__(self, path, runner, n_tasks):
        self.path = Path(path)
        (self.path / "points").mkdir(parents=True, exist_ok=True)
        header = self.path / "sweep.json"
        if header.exists():
            _check_header(header, runner)
        write_text(header, json.dumps({"format": FORMAT, "runner": runner, "n_tasks": n_tasks}, indent=2) + "\n")
        self.index = open(_heal_tail(self.path / "index.jsonl"), "a", encoding="utf-8")

    def append(self, key, params, record):
        """Write the point's arrays and its index line (flushed to disk); the record as the index now reads it.

        Parameters
        ----------
        key : str
            the point's key (:func:`task_key`); its arrays go to ``points/<key>.npz``.
        params : dict
            the point's parameters, as the index line holds them.
        record : dict
            the point's record; its ``"arrays"`` ({name: ndarray}) is taken out and replaced by the file's name in the
            folder, or None when there are none.

        Returns
        -------
        dict
            the index line as read back (strict JSON: numbers that are not finite as None).
        """
        arrays = record.pop("arrays")
        record["arrays"] = None
        if arrays:
            name = f"points/{key}.npz"
            with atomic_path(self.path / name) as partial, open(partial, "wb") as file:
                np.savez(file, **arrays)
            record["arrays"] = name
        line = json.dumps(strict_json({"key": key, "params": params, **record}), ensure_ascii=False, allow_nan=False)
        self.index.write(line + "\n")
        self.index.flush()
        os.fsync(self.index.fileno())
        return json.loads(line)

    def close(self):
        self.index.close()


def _check_header(header, runner):
    """Refuse a folder whose ``sweep.json`` is not this sweep's (SweepError naming what differs)."""
    try:
        old = json.loads(header.read_text(encoding="utf-8"))
        problem = None if isinstance(old, dict) else f"not a JSON object: {_excerpt(json.dumps(old))}"
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        problem = f"not JSON: {exc}"
    if problem:
        raise SweepError(f"results folder {header.parent}: {header.name} is not a sweep's header ({problem}); use another "
                         f"folder (--out), or delete {header} to resume this folder with the present settings")
    before = old.get("runner")
    if old.get("format") != FORMAT or before != runner:
        if isinstance(before, dict) and isinstance(runner, dict):
            changed = sorted(k for k in before.keys() | runner.keys() if before.get(k) != runner.get(k))
            what = ", ".join(f"{k} {before.get(k)!r} there, {runner.get(k)!r} now" for k in changed)
        else:
            what = f"runner {before!r} there, {runner!r} now"
        raise SweepError(f"results folder {header.parent} holds another sweep ({what}); resume it with the same "
                         "settings, or use another folder (--out)")


def _heal_tail(index):
    """``index`` with a last line that was cut short (no newline, not JSON) removed, and a newline after a last
    record that lacks one, so that the next record appended stands on its own line.  Returns ``index``."""
    if not index.exists():
        return index
    with open(index, "rb+") as file:
        data = file.read()
        if not data or data.endswith(b"\n"):
            return index
        start = data.rfind(b"\n") + 1
        try:
            json.loads(data[start:])
            file.write(b"\n")
        except ValueError:  # JSONDecodeError or UnicodeDecodeError: the line was being written when the process died
            number = data.count(b"\n") + 1
            warnings.warn(f"{index} line {number}: cut short ({_excerpt(data[start:].decode('utf-8', 'replace'))}); "
                          "removed (a point it recorded is run again)", stacklevel=3)
            file.truncate(start)
        file.flush()
        os.fsync(file.fileno())
    return index
