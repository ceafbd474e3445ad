"""Derivation in worker processes (derive/parallel.py): the same files as in one process, and the same errors.

The reference is the derivation in this process (``workers=1``), the path every release before the workers took;
the committed generated/ files, written by the parallel default, are compared with it in test_emit.py
(``test_committed_generated_is_what_derive_writes``) and by a fresh ``rotorgen derive`` there.
"""

import dataclasses

import pytest

import rotorgen as rg
from rotorgen.derive import api, parallel
from rotorgen.derive.elements import axial_load, rigid_disc
from rotorgen.runtime.errors import OptionError


def _written(derived):
    return {path.name: path.read_text(encoding="utf-8") for path in derived.files}


def test_workers_write_what_one_process_writes(tmp_path):
    """A lumped model (SymPy's expressions) and a shaft model (the polynomial ring) derived by two processes, this one
    and a spawned worker (which takes the first model it finds queued): byte-identical files and equal matrices to the
    derivation of both in this process."""
    models = [rigid_disc(), axial_load()]
    serial = rg.derive(energies=models, out=tmp_path / "serial", workers=1)
    both = rg.derive(energies=models, out=tmp_path / "parallel", workers=2)
    assert _written(both) == _written(serial)
    assert len(_written(serial)) == 5  # two modules, two data files, __init__.py
    for a, b in zip(serial.elements, both.elements):
        assert a.dofs == b.dofs and a.matrices == b.matrices and a.F == b.F


def test_an_error_in_a_worker_names_the_model(tmp_path):
    """Whichever process derives it, the model that cannot be derived is named, as in one process."""
    import sympy as sp

    from rotorgen.derive import energies as en
    from rotorgen.derive.errors import DerivationError
    from rotorgen.derive.symbols import m_d

    disc = rigid_disc()
    odd = dataclasses.replace(disc, name="odd", strain=m_d * sp.sin(en.vd))
    with pytest.raises(DerivationError, match=r"odd: the energies are not polynomial in the fields \(sin\(v\(t\)\)\)"):
        rg.derive(energies=[odd, disc], out=tmp_path, workers=2)


class _LocalTitle(str):
    """A str of a class another process cannot import (it is not at module level of an importable module): the kind
    of object a user's energies file may put in a model."""


def test_models_another_process_cannot_import_are_derived_here(tmp_path):
    local = type("Local", (_LocalTitle,), {})  # defined here, not importable by name
    disc = rigid_disc()
    odd = dataclasses.replace(disc, name="odd_disc", title=local(disc.title))
    assert not parallel.picklable([odd]) and parallel.picklable([disc])
    derived = rg.derive(energies=[disc, odd], out=tmp_path / "out", workers=2)
    files = _written(derived)
    assert files["odd_disc.py"] == files["rigid_disc.py"].replace("rigid_disc", "odd_disc")


def test_worker_count():
    assert parallel.worker_count(None, 1) == 1
    assert parallel.worker_count(3, 2) == 2
    assert parallel.worker_count(1, 5) == 1
    assert 1 <= parallel.worker_count(None, 1000) == parallel.idle_cores() <= parallel.usable_cores()


def test_idle_cores_leave_out_the_busy_ones(monkeypatch):
    """The 1-minute load average of the machine's other work takes cores away, never the last one."""
    monkeypatch.setattr(parallel, "usable_cores", lambda: 4)
    for load, idle in ((0.0, 4), (0.4, 4), (1.6, 2), (3.7, 1), (12.0, 1)):
        monkeypatch.setattr(parallel.os, "getloadavg", lambda load=load: (load, load, load))
        assert parallel.idle_cores() == idle, load
    monkeypatch.delattr(parallel.os, "getloadavg")
    assert parallel.idle_cores() == 4


@pytest.mark.parametrize("workers", [0, -1, 1.5, True, "2"])
def test_bad_workers_are_refused_by_name(workers, tmp_path):
    with pytest.raises(OptionError, match=f"workers = {workers!r}: allowed is a whole number >= 1"):
        rg.derive(energies=[rigid_disc()], out=tmp_path, workers=workers)


def test_builtin_model_names_are_those_the_workers_are_sized_for(builtin_elements):
    assert tuple(el.model.name for el in builtin_elements) == api.BUILTIN_MODELS
