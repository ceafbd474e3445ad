"""Compile CasADi functions to C, cached on disk under a hash of the serialised function.

``compiled(f)`` generates C for ``f``, compiles it with the system compiler into a shared
library under ``$ROTORGEN_CACHE`` (default ``~/.cache/rotorgen``), named by the SHA-256 of
``f.serialize()`` and the flags, and loads it with ``casadi.external``.  Reuse is decided by that
content hash alone.  Where no compiler is found, or compiling fails, it says so once (``logging``)
and returns ``f`` itself, evaluated by CasADi's virtual machine.

The default flags, :data:`FLAGS`, optimise for the machine that compiles (``-O3 -march=native``)
without changing a single result: no fast-math, no contraction of a·b + c into a fused
multiply-add (``-ffp-contract=off``), so the code computes the same IEEE operations in the same
order as at ``-O2`` (the transients of the tests are bit-identical), only faster (the turbocharger's
SDIRK4 step 18 %, its Newmark step 13 %; benchmarks/RESULTS_transient.md).  ``-fno-math-errno``
lets √ be the processor's instruction (the generated code never reads errno).  Code built with
``-march=native`` runs only on processors like the one that built it, so its cache key holds that
processor's description (a cache shared between machines keeps one library each); a compiler
that rejects the flags gets :data:`PORTABLE_FLAGS` instead.

A cached library is loaded only if it is the file its build wrote: each build records the library's
SHA-256 beside it (``<name>.sha256``), and a library that differs from its record (cut short, 0 bytes,
overwritten) or that the dynamic loader refuses is compiled again, with a logged warning.  The check
comes first because a truncated library can crash the loader (SIGBUS) rather than fail.  A library is
compiled to a temporary name and renamed into place (:func:`rotorgen.runtime.files.atomic_path`),
so that a compile killed half-way never leaves a torn library under the cache name.

:class:`Upgradable` compiles a function quickly first (:data:`QUICK_FLAGS`) and with :data:`FLAGS` in a background
compiler process when asked (a transient that will run long enough to gain, docs/transient.md).
"""

import atexit
import functools
import hashlib
import logging
import os
import platform
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from rotorgen.runtime.files import atomic_path, write_text

log = logging.getLogger("rotorgen")
_warned = set()


def cache_dir():
    return Path(os.environ.get("ROTORGEN_CACHE", Path.home() / ".cache" / "rotorgen"))


def compiler():
    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")


def _once(key, message):
    if key not in _warned:
        _warned.add(key)
        log.warning(message)


FLAGS = ("-O3", "-march=native", "-fno-math-errno", "-ffp-contract=off")
PORTABLE_FLAGS = ("-O2",)
#: The quick first build of an :class:`Upgradable` function: about half of FLAGS' compile time on the bundled rotor's
#: transient block, about 10 % slower a step; the same IEEE operations in the same order (no fast-math, no
#: contraction), so that its results are bit-identical to the optimised build's.
QUICK_FLAGS = ("-O1", "-march=native", "-fno-math-errno", "-ffp-contract=off")


@functools.lru_cache(maxsize=None)
def processor():
    """A description of this machine's processor, for the cache key of ``-march=native`` code:
    the architecture and, where /proc/cpuinfo tells them (Linux), the model and feature flags."""
    parts = [platform.machine(), platform.processor()]
    try:
        with open("/proc/cpuinfo") as info:
            seen = set()
            for line in info:
                key = line.split(":")[0].strip()
                if key in ("vendor_id", "model name", "flags", "Features", "CPU implementer", "CPU part") and key not in seen:
                    seen.add(key)
                    parts.append(line.strip())
    except OSError:
        pass
    return "\n".join(parts)


def _build(f, cc, flags, library):
    """Compile ``f`` with ``flags`` into ``library`` and record its SHA-256; the compiler's message if that fails,
    else None."""
    with tempfile.TemporaryDirectory() as tmp:
        source = Path(tmp) / f"{library.stem}.c"
        gen = ca.CodeGenerator(source.name, {"with_header": False})
        gen.add(f)
        gen.generate(tmp + os.sep)
        try:
            with atomic_path(library) as partial:  # concurrent runs never load a half-written library
                subprocess.run([cc, *flags, "-shared", "-fPIC", "-o", str(partial), str(source), "-lm"],
                               capture_output=True, text=True, check=True)
                write_text(_record(library), _sha256(partial))
        except subprocess.CalledProcessError as exc:
            return exc.stderr.strip()[:300] or f"{cc} ended with status {exc.returncode}"
        except OSError as exc:  # the compiler named by CC cannot be run
            return f"{cc}: {exc}"
    return None


def _record(library):
    """The file that holds the SHA-256 of ``library`` as its build wrote it."""
    return library.with_suffix(".sha256")


def _sha256(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _load(f, library):
    """(``f`` loaded from ``library``, None), or (None, why not): the library differs from its build's record or the
    dynamic loader refuses it."""
    try:
        intact = _record(library).read_text(encoding="utf-8").strip() == _sha256(library)
    except FileNotFoundError:
        return None, f"its build left no record {_record(library).name} (an older rotorgen's, or its build was killed)"
    except (OSError, UnicodeDecodeError) as exc:
        return None, f"{type(exc).__name__}: {exc}"
    if not intact:
        return None, f"it differs from the SHA-256 its build recorded in {_record(library).name} (cut short or overwritten)"
    try:
        return ca.external(f.name(), str(library)), None
    except RuntimeError as exc:
        return None, f"the loader refused it: {_loader_reason(str(exc))}"


def _loader_reason(message):
    """The dynamic loader's reason in CasADi's message, which tries the path under each of its search directories:
    the attempt that found the file ("invalid ELF header", "file too short"), else the message's first line."""
    found = [line.split("Error code:", 1)[1].strip() for line in message.splitlines()
             if "Error code:" in line and "No such file or directory" not in line]
    return (found or message.strip().splitlines() or [""])[0][:300]


def compiled(f: ca.Function, flags=None) -> ca.Function:
    """``f`` compiled to a shared library (cached), or ``f`` itself where that is not possible.

    A cached library that is damaged is compiled again (module docstring).

    Parameters
    ----------
    f : casadi.Function
    flags : sequence of str, optional
        the compiler's options (None: :data:`FLAGS`, and if the compiler rejects those the portable
        :data:`PORTABLE_FLAGS` before giving up).

    Returns
    -------
    casadi.Function
        the compiled function, or ``f``.
    """
    cc = compiler()
    if cc is None:
        _once("nocc", "no C compiler found (set CC); CasADi functions run in CasADi's virtual machine")
        return f
    attempts = [tuple(flags)] if flags is not None else [a for a in (tuple(FLAGS), PORTABLE_FLAGS) if a not in _rejected]
    directory = cache_dir()
    serial = f.serialize().encode()
    failure = "no flags left to try"
    for k, attempt in enumerate(attempts):  # the preferred flags' build, cached or new, before any other
        library = directory / f"{f.name()}_{_digest(serial, attempt)}.so"
        if library.exists():
            loaded, damage = _load(f, library)
            if loaded is not None:
                return loaded
            log.warning(f"the cached library {library} cannot be used ({damage}); compiling it again")
        directory.mkdir(parents=True, exist_ok=True)
        failure = _build(f, cc, attempt, library)
        if failure is None:
            loaded, failure = _load(f, library)
        if failure is None:
            if k and flags is None:  # the default flags failed where the portable ones work: not again
                _rejected.add(attempts[0])
                _once("flags", f"the compiler rejected {' '.join(attempts[0])}; compiling with {' '.join(attempt)}")
            return loaded
    _once(("ccfail", f.name()), f"compiling {f.name()} failed ({failure}); using CasADi's virtual machine")
    return f


_rejected = set()  # default flag sets this process's compiler rejected


class Upgradable:
    """A function compiled quickly now (:data:`QUICK_FLAGS`) and with :data:`FLAGS` in the background when asked:
    :meth:`current` is the best build there is (the optimised one at once where the cache holds it).

    The optimised build is a compiler process of its own (it runs on another core while the quick build computes);
    :meth:`current` takes it up once it is done and intact, between two calls, and the results do not change (the same
    operations in the same order).  A build still running when the process ends is stopped and its files removed.
    Where no compiler is found or the quick build fails, ``current()`` is ``f`` itself (CasADi's virtual machine).

    Parameters
    ----------
    f : casadi.Function
    """

    def __init__(self, f: ca.Function):
        self.f, self._job, self.optimised = f, None, False
        cc = compiler()
        if cc is not None and tuple(FLAGS) not in _rejected:
            library = cache_dir() / f"{f.name()}_{_digest(f.serialize().encode(), FLAGS)}.so"
            loaded = _load(f, library)[0] if library.exists() else None
            if loaded is not None:
                self.function, self.optimised = loaded, True
                return
        self.function = compiled(f, QUICK_FLAGS) if cc is not None else compiled(f)
        if self.function is f and cc is not None:  # the quick flags failed: the default path (portable flags, VM)
            self.function = compiled(f)
            self.optimised = True  # nothing better to wait for

    def upgrade(self):
        """Start the optimised build in the background (once; nothing where there is no quick build to improve)."""
        if self.optimised or self._job is not None or self.function is self.f:
            return
        directory = cache_dir()
        library = directory / f"{self.f.name()}_{_digest(self.f.serialize().encode(), FLAGS)}.so"
        work = Path(tempfile.mkdtemp(prefix=".build-", dir=directory))
        source = work / f"{library.stem}.c"
        gen = ca.CodeGenerator(source.name, {"with_header": False})
        gen.add(self.f)
        gen.generate(str(work) + os.sep)
        partial = work / library.name
        process = subprocess.Popen([compiler(), *FLAGS, "-shared", "-fPIC", "-o", str(partial), str(source), "-lm"],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        self._job = (process, partial, library, work)
        _running.add(self)

    def current(self):
        """The best build there is now: the optimised one once its background build is done, else the quick one.

        Returns
        -------
        casadi.Function
        """
        if self._job is not None and self._job[0].poll() is not None:
            process, partial, library, work = self._job
            self._job = None
            _running.discard(self)
            if process.returncode == 0:
                write_text(_record(library), _sha256(partial))
                os.replace(partial, library)
                loaded, why = _load(self.f, library)
                if loaded is not None:
                    self.function = loaded
                else:
                    log.warning(f"the optimised build of {self.f.name()} cannot be loaded ({why}); keeping the quick one")
            else:
                _once(("optfail", self.f.name()), f"the optimised build of {self.f.name()} failed "
                      f"({process.stderr.read().strip()[:300]}); keeping the quick one")
            shutil.rmtree(work, ignore_errors=True)
            self.optimised = True
        return self.function

    def wait(self):
        """Start the optimised build if it has not been, wait for it and return it (:meth:`current`)."""
        self.upgrade()
        if self._job is not None:
            self._job[0].wait()
        return self.current()

    def stop(self):
        """Stop a background build and remove its files (at the process's end)."""
        if self._job is not None:
            process, _, _, work = self._job
            process.kill()
            process.wait()
            shutil.rmtree(work, ignore_errors=True)
            self._job = None


_running = set()  # Upgradable functions with a background build, stopped at exit


@atexit.register
def _stop_builds():
    for function in list(_running):
        function.stop()


def _digest(serial, flags):
    """The cache key: the serialised function, the flags and, for native code, the processor."""
    key = serial + " ".join(flags).encode()
    if "-march=native" in flags:
        key += processor().encode()
    return hashlib.sha256(key).hexdigest()[:24]


class BufferedCall:
    """Calls of a casadi.Function on NumPy buffers, without CasADi's DM conversions: ``Function.buffer``.

    A DM round trip costs tens of microseconds a call, which for small functions called often (a block of
    a transient's states, the AFT samples of a harmonic balance) is as much as the evaluation itself.
    ``call(*inputs, out=None)`` returns the outputs as NumPy arrays in their shapes; the first is written
    into ``out`` (its transpose has that output's shape, column-major) if given.  The outputs are copied
    out under a lock, so that threads may share one BufferedCall.  Every output must be dense.
    """

    def __init__(self, function):
        import threading

        import numpy as np

        self._np = np
        self.name = function.name()
        self.lock = threading.Lock()
        self.buffer, self.trigger = function.buffer()
        sizes = [function.size_in(i) for i in range(function.n_in())]
        self.shapes = [function.size_out(i) for i in range(function.n_out())]
        if any(function.nnz_out(i) != r * c for i, (r, c) in enumerate(self.shapes)):
            raise ValueError(f"{function.name()}: outputs must be dense for buffered calls")
        self.args = [np.zeros(r * c) for r, c in sizes]
        self.res = [np.zeros(r * c) for r, c in self.shapes]
        for i, a in enumerate(self.args):
            self.buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self.res):
            self.buffer.set_res(i, memoryview(r))

    def __call__(self, *inputs, out=None):
        np = self._np
        with self.lock:
            for a, x in zip(self.args, inputs):
                a[:] = np.ravel(np.asarray(x, float), order="F")
            if out is not None and not (out.flags.c_contiguous and out.size == self.res[0].size):
                raise ValueError("out: a C-contiguous array of the first output's size is needed")
            first = self.res[0] if out is None else out.reshape(-1)
            self.buffer.set_res(0, memoryview(first))
            self.trigger()
            if self.buffer.ret():
                raise RuntimeError(f"evaluating {self.name} failed")
            rest = [r.reshape(shape, order="F").copy() for r, shape in zip(self.res[1:], self.shapes[1:])]
            return [self.res[0].reshape(self.shapes[0], order="F").copy() if out is None else out.T, *rest]


def buffered(function):
    """A :class:`BufferedCall` of ``function``, its outputs made dense first where they are not (a wrapper with the
    same inputs): for functions called from NumPy a few times a run.

    Parameters
    ----------
    function : casadi.Function

    Returns
    -------
    BufferedCall
    """
    if any(function.nnz_out(i) != function.numel_out(i) for i in range(function.n_out())):
        args = [ca.MX.sym(function.name_in(i), function.sparsity_in(i)) for i in range(function.n_in())]
        outs = function.call(args)
        function = ca.Function(f"{function.name()}_dense", args, [ca.densify(x) for x in outs],
                               function.name_in(), function.name_out())
    return BufferedCall(function)
