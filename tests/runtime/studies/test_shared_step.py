"""A sweep compiles its step once for all its points, before any runs, and its workers take the dearest points first.

References: the number of compiled libraries is counted in the on-disk cache (runtime/compile.py names one file per
function and flags); the compiled points are checked against the same sweep in CasADi's virtual machine, a second
evaluation of the same step (the compiled code computes the same IEEE operations in the same order: no fast-math,
no contraction, runtime/compile.py), so they must agree to round-off.  The order of the points is read from the
start times each point records.
"""

import sys
import time

import cloudpickle
import dask
import numpy as np
import pytest

from rotorgen.runtime.forces.linear_bearing import LinearBearing
from rotorgen.runtime.model.rotor import Damping, Disc, Material, Rotor, ShaftSection, Unbalance
from rotorgen.runtime.model.toml_io import to_toml
from rotorgen.runtime.studies import sweep as sw
from rotorgen.runtime.studies.poincare_point import PoincarePoint
from rotorgen.runtime.studies.strobe import COMPILE_MIN_STEPS
from rotorgen.runtime.studies.tasks import TransientPoint, monte_carlo_tasks, speed_tasks

distributed = pytest.importorskip("distributed")
cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the runner below, sent to the workers by value

STEEL = Material(E=2.1e11, rho=7800.0, nu=0.3)
JEFFCOTT = Rotor(  # a Jeffcott rotor: 2 elements, a mid-span disc on two linear bearings, 12 DOFs
    sections=(ShaftSection(0.4, 0.02, STEEL, n_elements=2),),
    discs=(Disc(1, 4.0, 0.015, 0.03),),
    bearings=(LinearBearing(0, 1e7 * np.eye(2), 40 * np.eye(2)), LinearBearing(2, 1e7 * np.eye(2), 40 * np.eye(2))),
    unbalances=(Unbalance(1, 2e-5),),
    gravity=(-9.81, 0.0), damping=Damping(alpha=1.0, beta=1e-5), name="jeffcott",
)
T_END = 0.05  # 500 steps a point: one block


@pytest.fixture(scope="module")
def cache_and_client(tmp_path_factory):
    """A compile cache of the module's own (set before the workers start: they read it from their environment) and the
    LocalCluster a sweep makes for itself, of 2 workers."""
    folder = tmp_path_factory.mktemp("compile-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ROTORGEN_CACHE", str(folder))
        cluster = sw.local_cluster(2)
        client = distributed.Client(cluster)
        yield folder, client
        client.close()
        cluster.close()


def libraries(folder):
    return sorted(p.name for p in folder.glob("*.so"))


def test_a_sweep_compiles_its_step_once_for_every_speed_and_draw_and_equals_the_virtual_machine(cache_and_client,
                                                                                                  tmp_path):
    """Six speeds and three unbalance draws on two workers: one library in the cache (nothing more compiled by the
    workers, no background build), with results equal to the virtual machine's to round-off."""
    folder, client = cache_and_client
    tasks = speed_tasks([600.0, 1500.0, 2400.0, 3300.0, 4200.0, 5100.0]) + monte_carlo_tasks([3000.0], 3, 7, 0.2, 0.0)
    compiled = sw.sweep(tasks, TransientPoint(to_toml(JEFFCOTT), T_END, compile=True), tmp_path / "c", scheduler=client)
    assert compiled.status == ("done",) * len(tasks), compiled.errors
    assert len(libraries(folder)) == 1 and not list(folder.glob(".build-*"))
    assert {r["worker"] for r in compiled.records} == set(client.scheduler_info()["workers"])  # both took points
    # a linear rotor at constant speed: Newton's first iteration is exact, no block is redone in the VM
    assert [r["values"]["retries"] for r in compiled.records] == [0] * len(tasks)
    vm = sw.sweep(tasks, TransientPoint(to_toml(JEFFCOTT), T_END, compile=False), tmp_path / "vm", workers=1)
    for k in range(len(tasks)):
        a, b = compiled.arrays(k), vm.arrays(k)
        scale = np.abs(b["q_end"]).max()
        np.testing.assert_allclose(a["q_end"], b["q_end"], rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(compiled.records[k]["values"]["peak_to_peak_v_m"],
                                   vm.records[k]["values"]["peak_to_peak_v_m"], rtol=1e-10)
    again = sw.sweep(speed_tasks([700.0, 800.0]), TransientPoint(to_toml(JEFFCOTT), T_END, compile=True),
                     tmp_path / "again", scheduler=client)  # a later sweep of the same structure loads it
    assert again.status == ("done", "done") and len(libraries(folder)) == 1


def test_auto_compiles_a_sweep_whose_steps_in_all_exceed_the_threshold(cache_and_client, monkeypatch):
    """``compile="auto"`` is decided on the sweep's steps in all (the compile is shared), not on a point's."""
    folder, _ = cache_and_client
    monkeypatch.setenv("ROTORGEN_CACHE", str(folder))  # the first test's library, if it ran first
    runner = TransientPoint(to_toml(JEFFCOTT), T_END)
    below = [{"speed_rpm": 1000.0 + k} for k in range(COMPILE_MIN_STEPS // int(round(T_END / runner.h)))]
    assert runner.prepare(below, sw.WorkerCache()).compile is False
    assert runner.prepare(below + [{"speed_rpm": 999.0}], sw.WorkerCache()).compile is True
    assert len(libraries(folder)) == 1
    assert TransientPoint(to_toml(JEFFCOTT), T_END, compile=False).prepare(below * 2, sw.WorkerCache()).compile is False


def test_a_bifurcation_sweep_of_short_points_compiles_its_step_once_and_equals_the_virtual_machine(tmp_path,
                                                                                                  monkeypatch):
    """Ten Poincaré points of 6,000 steps: each alone below COMPILE_MIN_STEPS (by itself a point would run in the VM),
    together above it: "auto" compiles the step once, before the points (one library in a fresh cache), and every
    point's once-per-revolution samples equal the VM's to round-off."""
    monkeypatch.setenv("ROTORGEN_CACHE", str(tmp_path / "cache"))
    runner = PoincarePoint(to_toml(JEFFCOTT), node=1, t_end=0.6, skip=0.5)
    tasks = speed_tasks(list(np.linspace(1200.0, 4800.0, 10)))
    assert 6000 < COMPILE_MIN_STEPS < 10 * 6000
    auto = sw.sweep(tasks, runner, tmp_path / "auto", workers=1)
    vm = sw.sweep(tasks, PoincarePoint(to_toml(JEFFCOTT), node=1, t_end=0.6, skip=0.5, compile=False), tmp_path / "vm",
                  workers=1)
    assert auto.status == vm.status == ("done",) * len(tasks) and len(libraries(tmp_path / "cache")) == 1
    for k in range(len(tasks)):
        a, b = auto.arrays(k)["samples"], vm.arrays(k)["samples"]
        assert len(a) == len(b) >= 6  # the second half of 12–48 revolutions
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(b).max())


class Stamped:
    """A point that records when it started and lasts 0.2 s; its cost is its x."""

    def cost(self, params):
        return params["x"]

    def __call__(self, params, cache):
        start = time.time()
        time.sleep(0.2)
        return {"start": start}


def test_the_workers_take_the_dearest_points_first(cache_and_client, tmp_path):
    """Points listed cheapest first start dearest first: the two first to start are the two dearest."""
    _, client = cache_and_client
    result = sw.sweep([{"x": float(x)} for x in range(6)], Stamped(), tmp_path, scheduler=client)
    order = np.argsort(result.values("start"))
    assert sorted(order[:2]) == [4, 5] and sorted(order[-2:]) == [0, 1]


def test_the_sweeps_own_workers_run_no_statistical_profiler(cache_and_client):
    """Dask's default (distributed.yaml, ``distributed.worker.profile.enabled: True``) samples every worker thread's
    stack every 10 ms for a dashboard the sweep does not start: its workers have it off, one thread each."""
    _, client = cache_and_client
    assert dask.config.get("distributed.worker.profile.enabled") is True  # the default, here
    seen = client.run(lambda: dask.config.get("distributed.worker.profile.enabled"))
    assert list(seen.values()) == [False, False]
    assert {w["nthreads"] for w in client.scheduler_info()["workers"].values()} == {1}
