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
"""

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
    """Compile ``f`` with ``flags`` into ``library``; the compiler's message if that fails, else None."""
    with tempfile.TemporaryDirectory() as tmp:
        source = Path(tmp) / f"{library.stem}.c"
        gen = ca.CodeGenerator(source.name, {"with_header": False})
        gen.add(f)
        gen.generate(tmp + os.sep)
        partial = library.with_suffix(f".{os.getpid()}.tmp")
        result = subprocess.run([cc, *flags, "-shared", "-fPIC", "-o", str(partial), str(source), "-lm"],
                                capture_output=True, text=True)
        if result.returncode != 0:
            return result.stderr.strip()[:300]
        partial.replace(library)  # atomic: concurrent runs never load a half-written library
    return None


def compiled(f: ca.Function, flags=None) -> ca.Function:
    """``f`` compiled to a shared library (cached), or ``f`` itself where that is not possible.

    ``flags``: the compiler's options (None: :data:`FLAGS`, and if the compiler rejects those the
    portable :data:`PORTABLE_FLAGS` before giving up)."""
    cc = compiler()
    if cc is None:
        _once("nocc", "rotorgen: no C compiler found (set CC); CasADi functions run in CasADi's virtual machine")
        return f
    attempts = [tuple(flags)] if flags is not None else [a for a in (tuple(FLAGS), PORTABLE_FLAGS) if a not in _rejected]
    directory = cache_dir()
    serial = f.serialize().encode()
    failure = "no flags left to try"
    for k, attempt in enumerate(attempts):  # the preferred flags' build, cached or new, before any other
        library = directory / f"{f.name()}_{_digest(serial, attempt)}.so"
        if library.exists():
            return ca.external(f.name(), str(library))
        directory.mkdir(parents=True, exist_ok=True)
        failure = _build(f, cc, attempt, library)
        if failure is None:
            if k and flags is None:  # the default flags failed where the portable ones work: not again
                _rejected.add(attempts[0])
                _once("flags", f"rotorgen: the compiler rejected {' '.join(attempts[0])}; compiling with {' '.join(attempt)}")
            return ca.external(f.name(), str(library))
    _once(("ccfail", f.name()), f"rotorgen: compiling {f.name()} failed ({failure}); using CasADi's virtual machine")
    return f


_rejected = set()  # default flag sets this process's compiler rejected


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
    """A :class:`BufferedCall` of ``function``, its outputs made dense first where they are not
    (a wrapper with the same inputs): for functions called from NumPy a few times a run."""
    if any(function.nnz_out(i) != function.numel_out(i) for i in range(function.n_out())):
        args = [ca.MX.sym(function.name_in(i), function.sparsity_in(i)) for i in range(function.n_in())]
        outs = function.call(args)
        function = ca.Function(f"{function.name()}_dense", args, [ca.densify(x) for x in outs],
                               function.name_in(), function.name_out())
    return BufferedCall(function)
