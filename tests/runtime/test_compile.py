"""The compile cache: default flags, their fallback, and the processor in the key of native code."""

import logging

import casadi as ca
import numpy as np
import pytest

from rotorgen.runtime import compile as compile_module
from rotorgen.runtime.compile import compiled

pytestmark = pytest.mark.skipif(compile_module.compiler() is None, reason="no C compiler")


def _function():
    x = ca.SX.sym("x", 3)
    # sqrt, sin and a product-sum: the operations -fno-math-errno and -ffp-contract=off are about
    return ca.Function("probe", [x], [ca.vertcat(ca.sqrt(x[0]) * x[1] + x[2], ca.sin(x[1]) * x[2] + x[0])])


def test_default_flags_give_the_virtual_machine_bit_for_bit(tmp_path, monkeypatch):
    """-O3 -march=native without fast-math and without FMA contraction computes the same IEEE operations
    as CasADi's virtual machine: equal to the last bit on many arguments."""
    monkeypatch.setenv("ROTORGEN_CACHE", str(tmp_path))
    f = _function()
    fast = compiled(f)
    assert fast is not f and len(list(tmp_path.glob("probe_*.so"))) == 1
    args = np.random.default_rng(1).uniform(0.1, 10.0, (3, 500))
    assert np.array_equal(np.array(fast(args)), np.array(f(args)))


def test_flags_the_compiler_rejects_fall_back_to_portable_ones(tmp_path, monkeypatch):
    monkeypatch.setenv("ROTORGEN_CACHE", str(tmp_path))
    monkeypatch.setattr(compile_module, "FLAGS", ("-O2", "--no-such-option-rotorgen"))
    monkeypatch.setattr(compile_module, "_rejected", set())
    f = _function()
    fast = compiled(f)
    assert fast is not f  # built with PORTABLE_FLAGS
    assert float(fast([4.0, 2.0, 1.0])[0]) == 5.0
    assert compile_module._rejected == {("-O2", "--no-such-option-rotorgen")}  # not tried again in this process
    assert compiled(f) is not f and len(list(tmp_path.glob("probe_*.so"))) == 1  # from the cache
    # explicit flags that fail are not replaced: the virtual machine, said once
    assert compiled(f, flags=("--no-such-option-rotorgen",)) is f


def test_native_code_is_cached_per_processor(tmp_path, monkeypatch):
    """A cache shared by two machines keeps one -march=native library for each processor."""
    monkeypatch.setenv("ROTORGEN_CACHE", str(tmp_path))
    f = _function()
    compiled(f)
    compiled(f)  # the same processor: from the cache
    assert len(list(tmp_path.glob("probe_*.so"))) == 1
    monkeypatch.setattr(compile_module, "processor", lambda: "another machine")
    compiled(f)
    assert len(list(tmp_path.glob("probe_*.so"))) == 2
    compiled(f, flags=("-O2",))  # portable code: no processor in its key
    monkeypatch.undo()
    monkeypatch.setenv("ROTORGEN_CACHE", str(tmp_path))
    compiled(f, flags=("-O2",))
    assert len(list(tmp_path.glob("probe_*.so"))) == 3


def test_buffered_calls_densify_sparse_outputs():
    """compile.buffered: a function with a structurally sparse output (here a diagonal) called on NumPy
    buffers gives CasADi's own result, zeros included."""
    x = ca.SX.sym("x", 3)
    f = ca.Function("diag_out", [x], [ca.diag(x * x), ca.sum1(x)])
    call = compile_module.buffered(f)
    J, s = call(np.array([1.0, 2.0, 3.0]))
    assert np.array_equal(J, np.diag([1.0, 4.0, 9.0])) and s.item() == 6.0


def _damaged(library, how):
    """``library`` damaged as a crash, a full disk or another program may leave it (and its record, for "garbage
    recorded": a file the loader refuses although its record matches)."""
    data = library.read_bytes()
    if how == "empty":
        library.write_bytes(b"")
    elif how == "truncated":
        library.write_bytes(data[: len(data) // 2])  # loading this would crash the loader (SIGBUS), not fail
    else:
        library.write_bytes(b"\x7fELF not a library" * 64)
        if how == "garbage recorded":
            compile_module._record(library).write_text(compile_module._sha256(library))


@pytest.mark.parametrize("how", ["empty", "truncated", "garbage", "garbage recorded"])
def test_a_damaged_cached_library_is_compiled_again(tmp_path, monkeypatch, caplog, how):
    """A cached library found damaged is rebuilt with a logged warning naming it, never loaded: the function
    computes what the symbolic one does, and the library in the cache is again the one its build recorded.
    (The library is built in one cache and copied to another, so that this process has never loaded the copy.)"""
    f = _function()
    monkeypatch.setenv("ROTORGEN_CACHE", str(tmp_path / "first"))
    compiled(f)
    cache = tmp_path / "copied"
    cache.mkdir()
    for file in (tmp_path / "first").iterdir():
        (cache / file.name).write_bytes(file.read_bytes())
    (library,) = cache.glob("probe_*.so")
    _damaged(library, how)
    monkeypatch.setenv("ROTORGEN_CACHE", str(cache))
    with caplog.at_level(logging.WARNING, logger="rotorgen"):
        again = compiled(f)
    assert f"the cached library {library} cannot be used" in caplog.text and "compiling it again" in caplog.text
    args = np.random.default_rng(2).uniform(0.1, 10.0, (3, 50))
    assert again is not f and np.array_equal(np.array(again(args)), np.array(f(args)))
    assert compile_module._record(library).read_text() == compile_module._sha256(library)
    assert {p.name for p in cache.iterdir()} == {library.name, compile_module._record(library).name}  # no temporaries


def test_a_compile_killed_half_way_leaves_no_library_under_the_cache_name(tmp_path, monkeypatch):
    """A compiler that has written part of its output when it is killed (SIGKILL): nothing under the cache name,
    no temporary file left, and the function runs in CasADi's virtual machine."""
    cc = tmp_path / "killed-cc"
    cc.write_text('#!/bin/sh\nwhile [ "$1" != "-o" ]; do shift; done\nprintf "half a library" > "$2"\nkill -9 $$\n')
    cc.chmod(0o755)
    monkeypatch.setenv("CC", str(cc))
    monkeypatch.setenv("ROTORGEN_CACHE", str(tmp_path / "cache"))
    f = _function()
    assert compiled(f, flags=("-O2",)) is f
    assert list((tmp_path / "cache").iterdir()) == []


def test_an_upgradable_function_computes_the_same_quick_and_optimised(tmp_path, monkeypatch):
    """Upgradable: a quick build (-O1) at once, the optimised one (-O3) from a background compiler process on
    request, bit for bit the same results (no fast-math, no contraction); a new Upgradable of the same function takes
    the optimised library from the cache at once, and no build directory is left behind."""
    monkeypatch.setenv("ROTORGEN_CACHE", str(tmp_path))
    f = _function()
    function = compile_module.Upgradable(f)
    quick = function.current()
    assert quick is not f and not function.optimised and len(list(tmp_path.glob("probe_*.so"))) == 1
    function.upgrade()
    optimised = function.wait()
    assert function.optimised and optimised is not quick and len(list(tmp_path.glob("probe_*.so"))) == 2
    args = np.random.default_rng(2).uniform(0.1, 10.0, (3, 500))
    assert np.array_equal(np.array(quick(args)), np.array(optimised(args)))
    assert np.array_equal(np.array(optimised(args)), np.array(f(args)))
    again = compile_module.Upgradable(f)
    assert again.optimised and again.current() is not f
    assert not list(tmp_path.glob(".build-*"))


def test_a_failed_optimised_build_keeps_the_quick_one(tmp_path, monkeypatch, caplog):
    """The optimised build's compiler fails (flags it rejects): the quick build stays in use, said once, no build
    directory is left; a build still running when the process ends is stopped and removed (stop)."""
    monkeypatch.setenv("ROTORGEN_CACHE", str(tmp_path))
    f = _function()
    function = compile_module.Upgradable(f)
    quick = function.current()
    monkeypatch.setattr(compile_module, "FLAGS", ("-O3", "--no-such-option-rotorgen"))
    with caplog.at_level(logging.WARNING, logger="rotorgen"):
        assert function.wait() is quick
    assert "the optimised build of probe failed" in caplog.text and function.optimised
    monkeypatch.undo()
    monkeypatch.setenv("ROTORGEN_CACHE", str(tmp_path))
    other = compile_module.Upgradable(_function())
    quick_other = other.current()
    other.upgrade()
    assert list(tmp_path.glob(".build-*"))  # the background build's directory, while it runs
    other.stop()
    assert not list(tmp_path.glob(".build-*")) and other.current() is quick_other and not other.optimised
