"""Sweeps on Dask: identical to the serial run, resumable after Ctrl-C or SIGKILL, failures recorded, not fatal.

The claims are about bookkeeping and execution, so the references are the code's own serial,
uninterrupted run (and, for the analytic runner, the closed form y = x²): a point computed on a
Dask worker, or after a resume, must equal bit for bit the same point computed in one go here.
"""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import cloudpickle
import dask
import numpy as np
import pytest

from rotorgen.runtime.studies import sweep as sw
from rotorgen.runtime.studies.folder import read_index, task_key
from rotorgen.runtime.studies.poincare_point import PoincarePoint
from rotorgen.runtime.studies.tasks import (CampbellPoint, TransientPoint, apply_changes, grid_tasks,
                                            monte_carlo_tasks, perturbed, speed_tasks)
from rotorgen.runtime.cli.main import main
from rotorgen.runtime.forces.ball_bearing import BallBearing
from rotorgen.runtime.forces.linear_bearing import LinearBearing
from rotorgen.runtime.model.rotor import Damping, Disc, Material, Rotor, ShaftSection, Unbalance
from rotorgen.runtime.model.toml_io import to_toml
from rotorgen.runtime.units import RPM_PER_RAD_S

distributed = pytest.importorskip("distributed")
# The runners below live in this test module, which Dask's worker processes cannot import: send them by value.
cloudpickle.register_pickle_by_value(sys.modules[__name__])

STEEL = Material(E=2.1e11, rho=7800.0, nu=0.3)
TINY = Rotor(  # a shaft on two linear bearings with two discs: 16 DOFs, 500 steps in about 0.05 s
    sections=(ShaftSection(0.45, 0.025, STEEL, n_elements=3),),
    discs=(Disc(1, 5.0, 0.02, 0.04), Disc(3, 3.0, 0.012, 0.024)),
    bearings=(LinearBearing(0, 2e7 * np.eye(2), 50 * np.eye(2)), LinearBearing(2, 3e7 * np.eye(2), 50 * np.eye(2))),
    unbalances=(Unbalance(1, 1e-4), Unbalance(3, 1e-4, 1.0)),
    gravity=(-9.81, 0.0), damping=Damping(alpha=2.0, beta=2e-5), name="tiny",
)


def square(params, cache):
    """The closed form y = x², failing on purpose where asked."""
    if params.get("fail"):
        raise ArithmeticError(f"point {params['x']} made to fail")
    return {"y": params["x"] ** 2, "where": os.getpid(), "series": np.arange(3.0) * params["x"]}


def builds(params, cache):
    """How many objects this worker's cache has built after asking it for the tiny rotor's System."""
    cache.system(TINY)
    return {"builds": cache.builds}


def dies(params, cache):
    if params["x"] == 2:
        time.sleep(0.5)  # let the worker report the task it finished before (else Dask counts it as lost too)
        os._exit(1)  # the worker process dies under the task, as a lost node would
    return square(params, cache)


class Interrupting:
    """``square`` that raises KeyboardInterrupt (Ctrl-C) at its call number ``at``, counting its calls."""

    def __init__(self, at):
        self.at, self.calls = at, 0

    def describe(self):
        return "square"

    def __call__(self, params, cache):
        self.calls += 1
        if self.calls == self.at:
            raise KeyboardInterrupt
        return square(params, cache)


@pytest.fixture(scope="module")
def client():
    # No retries of a task whose worker died (the killed-worker test needs only one death), and one task per
    # worker at a time, so that a dying worker takes no innocent queued task with it.
    with dask.config.set({"distributed.scheduler.allowed-failures": 0, "distributed.scheduler.worker-saturation": 1.0}):
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def runner(t_end=0.05):
    return TransientPoint(to_toml(TINY), t_end, 1e-4, "newmark", start="rest", compile=False)


def same_points(a, b):
    assert a.status == b.status and a.keys == b.keys
    for k in range(len(a.tasks)):
        ra, rb = a.records[k], b.records[k]
        drop = ("wall_time_s", "worker", "transient_wall_time_s", "where")
        assert {k: v for k, v in ra["values"].items() if k not in drop} == {k: v for k, v in rb["values"].items() if k not in drop}
        xa, xb = a.arrays(k), b.arrays(k)
        assert xa.keys() == xb.keys() and all(np.array_equal(xa[n], xb[n]) for n in xa)


def test_two_local_workers_give_the_serial_results(tmp_path):
    """A LocalCluster of 2 worker processes (made by the sweep) gives the serial run's results, bit for bit."""
    tasks = speed_tasks([900.0, 1800.0, 2700.0, 3600.0])
    serial = sw.sweep(tasks, runner(), tmp_path / "serial", workers=1)
    parallel = sw.sweep(tasks, runner(), tmp_path / "parallel", workers=2)
    assert serial.status == ("done",) * 4 and not parallel.interrupted
    assert len({r["worker"] for r in parallel.records}) == 2  # both workers took points
    same_points(serial, parallel)
    assert all(v == "completed" for v in (r["values"]["status"] for r in parallel.records))


def test_each_worker_builds_the_system_once(client, tmp_path):
    result = sw.sweep([{"x": float(x)} for x in range(6)], builds, tmp_path, scheduler=client)
    assert result.values("builds").tolist() == [1.0] * 6


def test_scheduler_address_and_progress(client, tmp_path):
    seen = []
    result = sw.sweep([{"x": float(x)} for x in range(5)], square, tmp_path, scheduler=client.scheduler.address,
                      progress=seen.append)
    assert result.values("y").tolist() == [0.0, 1.0, 4.0, 9.0, 16.0]  # y = x²
    assert [(p.done, p.remaining) for p in seen] == [(k, 5 - k) for k in range(1, 6)]
    assert all(np.isfinite(p.eta_s) for p in seen) and seen[-1].eta_s == 0


def test_a_failing_point_is_recorded_and_the_others_complete(client, tmp_path):
    tasks = [{"x": float(x), "fail": x == 3} for x in range(6)]
    result = sw.sweep(tasks, square, tmp_path, scheduler=client)
    assert result.status == ("done",) * 3 + ("failed",) + ("done",) * 2
    error, trace = result.errors[3]
    assert error == "ArithmeticError: point 3.0 made to fail" and "in square" in trace
    line = [json.loads(x) for x in (tmp_path / "index.jsonl").read_text().splitlines() if '"failed"' in x]
    assert line[0]["params"] == tasks[3] and line[0]["error"] == error
    # A resume leaves the failed point alone unless asked to retry it.
    again = sw.sweep(tasks, square, tmp_path, workers=1)
    assert again.status == result.status and len((tmp_path / "index.jsonl").read_text().splitlines()) == 6
    tasks[3]["fail"] = False  # the cause fixed: a new point, run by the resume
    fixed = sw.sweep(tasks, square, tmp_path, workers=1)
    assert fixed.values("y")[3] == 9.0 and fixed.status == ("done",) * 6


def test_a_killed_worker_fails_its_point_only(client, tmp_path):
    result = sw.sweep([{"x": float(x)} for x in range(5)], dies, tmp_path, scheduler=client)
    assert result.status == ("done", "done", "failed", "done", "done")
    assert "KilledWorker" in result.errors[2][0]
    rerun = sw.sweep([{"x": float(x)} for x in range(5)], dies, tmp_path, workers=1, retry_failed=False)
    assert rerun.status == result.status


def test_ctrl_c_keeps_finished_points_and_the_resume_runs_only_the_rest(tmp_path):
    tasks = [{"x": float(x)} for x in range(6)]
    first = Interrupting(at=4)
    stopped = sw.sweep(tasks, first, tmp_path, workers=1)
    assert stopped.interrupted and stopped.status == ("done",) * 3 + ("not run",) * 3
    second = Interrupting(at=0)
    resumed = sw.sweep(tasks, second, tmp_path, workers=1)
    assert second.calls == 3 and resumed.status == ("done",) * 6 and not resumed.interrupted
    same_points(resumed, sw.sweep(tasks, square, tmp_path / "reference", workers=1))


def test_a_sweep_killed_with_sigkill_resumes_to_the_same_final_results(tmp_path):
    """The client process killed (SIGKILL, possibly mid-line) after some points; the resume completes the rest."""
    out = tmp_path / "killed"
    speeds = [700.0 * k for k in range(1, 9)]
    script = textwrap.dedent(f"""
        from rotorgen.runtime.studies import sweep as sw
        from rotorgen.runtime.studies.tasks import TransientPoint, speed_tasks
        runner = TransientPoint({to_toml(TINY)!r}, 0.4, 1e-4, "newmark", start="rest", compile=False)
        sw.sweep(speed_tasks({speeds!r}), runner, {str(out)!r}, workers=1)
    """)
    child = subprocess.Popen([sys.executable, "-c", script])
    index = out / "index.jsonl"
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and (not index.exists() or index.read_text().count("\n") < 3):
        time.sleep(0.02)
    child.send_signal(signal.SIGKILL)
    child.wait()
    n_before = len(read_index(out))
    assert 3 <= n_before < len(speeds)
    resumed = sw.sweep(speed_tasks(speeds), runner(0.4), out, workers=1)
    lines = [line for line in index.read_text().splitlines() if line.endswith("}")]
    assert len({json.loads(line)["key"] for line in lines}) == len(lines) == len(speeds)  # nothing computed twice
    same_points(resumed, sw.sweep(speed_tasks(speeds), runner(0.4), tmp_path / "reference", workers=1))


def test_a_torn_last_line_is_ignored(tmp_path):
    sw.sweep([{"x": 1.0}], square, tmp_path, workers=1)
    with open(tmp_path / "index.jsonl", "a") as f:
        f.write('{"key": "abc", "par')
    with pytest.warns(UserWarning, match="index.jsonl line 2: not a JSON record"):
        assert list(read_index(tmp_path)) == [task_key({"x": 1.0})]
    with pytest.warns(UserWarning, match="index.jsonl line 2: cut short .* removed"):
        assert sw.sweep([{"x": 1.0}, {"x": 2.0}], square, tmp_path, workers=1).values("y").tolist() == [1.0, 4.0]
    lines = (tmp_path / "index.jsonl").read_text().splitlines()
    assert [json.loads(line)["params"] for line in lines] == [{"x": 1.0}, {"x": 2.0}]  # the new record on its own line


class Counting:
    """``square``, counting the points it computes (as ``x`` values)."""

    def __init__(self):
        self.computed = []

    def describe(self):
        return sw.describe(square)

    def __call__(self, params, cache):
        self.computed.append(params["x"])
        return square(params, cache)


def test_a_damaged_index_and_damaged_point_files_are_detected_and_those_points_computed_again(tmp_path):
    """Every kind of damage, one point each: a null line, a line that is not an object, a record without its key,
    a deleted point file, a 0-byte one, a truncated one and a torn last line.  The resume warns naming each line or
    file, computes exactly the damaged points again (y = x² and the series x·(0, 1, 2) as from scratch), and every
    record it appends stands on its own line."""
    tasks = [{"x": float(x)} for x in range(6)]
    sw.sweep(tasks, square, tmp_path, workers=1)
    index = tmp_path / "index.jsonl"
    lines = index.read_text().splitlines()
    records = [json.loads(line) for line in lines]
    point = [tmp_path / r["arrays"] for r in records]
    (point[2]).unlink()
    point[3].write_bytes(b"")
    point[4].write_bytes(point[4].read_bytes()[:100])
    no_key = {k: v for k, v in records[1].items() if k != "key"}
    index.write_text("\n".join([lines[0], "null", "[1, 2]", json.dumps(no_key), lines[2], lines[3], lines[4],
                                lines[5][: len(lines[5]) // 2]]))
    again = Counting()
    with pytest.warns(UserWarning) as caught:
        resumed = sw.sweep(tasks, again, tmp_path, workers=1)
    said = "\n".join(str(w.message) for w in caught)
    for what in ("line 2: 'null' is not a record", "line 3: '[1, 2]' is not a record", "line 4: the record has no 'key'",
                 f"{point[2]} is missing", f"{point[3]} is not a .npz (zip) file (0 bytes)", f"{point[4]} is not a .npz",
                 "line 8: cut short"):
        assert what in said
    assert sorted(again.computed) == [1.0, 2.0, 3.0, 4.0, 5.0]  # point 0 was intact
    assert resumed.status == ("done",) * 6 and resumed.values("y").tolist() == [x * x for x in range(6)]
    assert all(np.array_equal(resumed.arrays(k)["series"], np.arange(3.0) * k) for k in range(6))
    assert all(json.loads(line) is not None or line == "null" for line in index.read_text().splitlines())
    assert [r["params"]["x"] for r in map(json.loads, index.read_text().splitlines()[7:])] == again.computed


def _strict(text):
    def refuse(constant):
        raise AssertionError(f"{constant} in a JSON file")

    return json.loads(text, parse_constant=refuse)


def test_records_are_strict_json_with_null_for_numbers_that_are_not_finite(tmp_path):
    def undefined(params, cache):
        return {"inf": float("inf"), "nan": np.nan, "list": [1.0, -np.inf], "finite": 2.5}

    result = sw.sweep([{"x": 1.0}], undefined, tmp_path, workers=1)
    record = _strict((tmp_path / "index.jsonl").read_text())
    assert record["values"] == {"inf": None, "nan": None, "list": [1.0, None], "finite": 2.5}
    assert np.isnan(result.values("inf")[0]) and np.isnan(result.values("nan")[0]) and result.values("finite")[0] == 2.5
    assert result.values("list")[0][0] == 1.0 and np.isnan(result.values("list")[0][1])
    assert sw.sweep([{"x": 1.0}], undefined, tmp_path, workers=1).records == result.records  # read back: the same
    with pytest.raises(sw.SweepError, match=r"tasks\[0\] = \{'x': inf\}: parameters must be JSON values \(finite"):
        sw.sweep([{"x": float("inf")}], square, tmp_path / "inf", workers=1)


def test_a_folder_whose_header_is_not_a_sweeps_is_refused_naming_it(tmp_path):
    (tmp_path / "sweep.json").write_text('{"format": "rotorgen-sw')
    with pytest.raises(sw.SweepError, match=r"sweep.json is not a sweep's header .* delete .*sweep.json to resume"):
        sw.sweep([{"x": 1.0}], square, tmp_path, workers=1)


def test_cli_sweep_keeps_the_finished_points_on_ctrl_c_and_says_how_to_resume(tmp_path, capsys, monkeypatch):
    """Ctrl-C (KeyboardInterrupt) in the third point's transient: exit 130, the two finished points in the index
    (strict JSON, one line each) and in summary.json, the resume instruction printed, no temporary file left; the
    same command again computes only the two points not run."""
    model = tmp_path / "tiny.toml"
    model.write_text(to_toml(TINY))
    out = tmp_path / "out"
    args = ["sweep", str(model), "--speeds-rpm", "1000:4000:4", "--t-end", "0.01", "--start", "rest",
            "--workers", "1", "--out", str(out), "--no-plots"]
    point = TransientPoint.__call__
    computed = []

    def interrupted_at_the_third(self, params, cache):
        if len(computed) == 2:
            raise KeyboardInterrupt
        computed.append(params["speed_rpm"])
        return point(self, params, cache)

    monkeypatch.setattr(TransientPoint, "__call__", interrupted_at_the_third)
    assert main(args) == 130
    assert "interrupted: run the same command again to resume" in capsys.readouterr().out
    lines = (out / "sweep" / "index.jsonl").read_text().splitlines()
    assert [_strict(line)["params"]["speed_rpm"] for line in lines] == computed == [1000.0, 2000.0]
    summary = _strict((out / "summary.json").read_text())["sweep"]
    assert summary["interrupted"] and [p["status"] for p in summary["points"]] == ["done", "done", "not run", "not run"]
    assert not [p.name for p in out.rglob(".*.tmp")]
    monkeypatch.setattr(TransientPoint, "__call__", lambda self, params, cache: computed.append(params["speed_rpm"])
                        or point(self, params, cache))
    assert main(args) == 0 and computed == [1000.0, 2000.0, 3000.0, 4000.0]


def test_bad_sweeps_say_what_is_wrong(tmp_path):
    with pytest.raises(sw.SweepError, match=r"tasks\[1\] .* repeats tasks\[0\]"):
        sw.sweep([{"x": 1.0}, {"x": 1.0}], square, tmp_path / "a", workers=1)
    with pytest.raises(sw.SweepError, match=r"tasks\[0\] .* JSON"):
        sw.sweep([{"x": object()}], square, tmp_path / "b", workers=1)
    with pytest.raises(sw.SweepError, match="workers = 0"):
        sw.sweep([{"x": 1.0}], square, tmp_path / "c", workers=0)
    sw.sweep(speed_tasks([1000.0]), runner(0.01), tmp_path / "d", workers=1)
    with pytest.raises(sw.SweepError, match="t_end 0.01 there, 0.02 now"):
        sw.sweep(speed_tasks([1000.0]), runner(0.02), tmp_path / "d", workers=1)


def test_monte_carlo_draws_are_seeded_and_scale_the_model():
    a = monte_carlo_tasks([1000.0, 2000.0], 4, seed=7, unbalance_spread=0.1, clearance_spread=0.2)
    assert a == monte_carlo_tasks([1000.0, 2000.0], 4, seed=7, unbalance_spread=0.1, clearance_spread=0.2)
    assert len(a) == 8 and [t["me_scale"] for t in a[:4]] == [t["me_scale"] for t in a[4:]]
    assert all(0.9 <= t["me_scale"] <= 1.1 and 0.8 <= t["clearance_scale"] <= 1.2 for t in a)
    ball = BallBearing(2, 8, 13.34e9, 20e-6, 0.031, 0.049)
    rotor = perturbed(Rotor(TINY.sections, TINY.discs, TINY.unbalances, (TINY.bearings[0], ball)), 1.1, 0.5)
    assert rotor.unbalances[0].me == pytest.approx(1.1e-4) and rotor.bearings[1].clearance == pytest.approx(10e-6)
    assert rotor.bearings[0] == TINY.bearings[0] and rotor.source == ""
    with pytest.raises(sw.SweepError, match="no ball bearing"):
        perturbed(TINY, 1.0, 1.1)


def test_cli_sweep_writes_the_index_and_a_summary_per_point(tmp_path, capsys):
    model = tmp_path / "tiny.toml"
    model.write_text(to_toml(TINY))
    out = tmp_path / "out"
    args = ["sweep", str(model), "--speeds-rpm", "1000:3000:3", "--t-end", "0.02", "--start", "rest",
            "--workers", "1", "--out", str(out), "--no-plots", "--json"]
    assert main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    points = summary["sweep"]["points"]
    assert [p["speed_rpm"] for p in points] == [1000.0, 2000.0, 3000.0]
    assert all(p["status"] == "done" and p["transient"] == "completed" and p["nodes"] == [1, 3] for p in points)
    assert "3 done, 0 failed, 0 remaining" in capsys.readouterr().err
    assert main(args) == 0 and len((out / "sweep" / "index.jsonl").read_text().splitlines()) == 3  # resumed: none rerun
    monte_carlo = ["sweep", str(model), "--speeds-rpm", "1000", "--t-end", "0.02", "--workers", "1", "--monte-carlo", "2",
                   "--out", str(tmp_path / "mc"), "--no-plots"]
    assert main(monte_carlo) == 2 and "no ball bearing" in capsys.readouterr().err
    assert main(monte_carlo + ["--clearance-spread", "0"]) == 0
    draws = json.loads((tmp_path / "mc" / "summary.json").read_text())["sweep"]["points"]
    assert [p["draw"] for p in draws] == [0, 1] and draws[0]["peak_to_peak_v_m"] != draws[1]["peak_to_peak_v_m"]


def test_cli_sweep_draws_the_waterfall_from_spectra_kept_per_point(tmp_path):
    """Each finished point keeps the spectrum of v at its nodes; the waterfall is drawn from them.  The rotor is
    linear and unbalanced, so at each speed its steady response is at 1× only: the largest line lies within one
    bin of Ω/2π (the unbalance forcing frequency)."""
    model = tmp_path / "tiny.toml"
    model.write_text(to_toml(TINY))
    out = tmp_path / "out"
    assert main(["sweep", str(model), "--speeds-rpm", "3000,6000,9000", "--t-end", "0.4", "--start", "equilibrium",
                 "--workers", "1", "--out", str(out)]) == 0
    assert (out / "waterfall.png").stat().st_size > 20_000
    records = read_index(out / "sweep").values()
    assert len(records) == 3
    for record in records:
        params = record["params"]
        with np.load(out / "sweep" / record["arrays"]) as arrays:
            f, a = arrays["spectrum_hz"], arrays["spectrum_v_m"]
        assert a.shape == (2, f.size)  # nodes 1 and 3
        peak = f[np.argmax(a[0])]
        assert abs(peak - params["speed_rpm"] / 60) <= f[1] - f[0]


# -- Campbell grids and Poincaré points through the sweep ---------------------------------------------

CAMPBELL_RPM = tuple(np.linspace(0.0, 30000.0, 7))


def test_a_campbell_grid_equals_direct_campbell_calls(tmp_path):
    """A 2×2 grid over a bearing stiffness and a disc mass: each point is campbell() of the model so changed, exactly."""
    from dataclasses import replace

    from rotorgen.runtime.system.assembly import assemble
    from rotorgen.runtime.linear.campbell import campbell

    tasks = grid_tasks({"bearing.0.kvv": [1e7, 4e7], "disc.1.mass": [3.0, 8.0]})
    assert tasks == [{"bearing.0.kvv": k, "disc.1.mass": m} for k in (1e7, 4e7) for m in (3.0, 8.0)]
    runner = CampbellPoint(to_toml(TINY), CAMPBELL_RPM, 4, (1.0,))
    result = sw.sweep(tasks, runner, tmp_path, workers=1)
    assert result.status == ("done",) * 4
    for k, t in enumerate(tasks):
        K = np.array(TINY.bearings[0].K, float)
        K[0, 0] = t["bearing.0.kvv"]
        rotor = replace(TINY, bearings=(replace(TINY.bearings[0], K=K), TINY.bearings[1]),
                        discs=(TINY.discs[0], replace(TINY.discs[1], mass=t["disc.1.mass"])))
        direct = campbell(assemble(rotor), np.asarray(CAMPBELL_RPM) / RPM_PER_RAD_S, 4, (1.0,))
        arrays = result.arrays(k)
        assert np.array_equal(arrays["frequency_hz"], direct.frequency_hz)
        assert np.array_equal(arrays["damping_ratio"], direct.damping_ratio)
        assert result.records[k]["values"]["critical_speeds_rpm"] == [c.speed * RPM_PER_RAD_S for c in direct.critical_speeds]
        assert len(direct.critical_speeds) >= 2
    # the stiffer bearing raises the first critical speed; the heavier disc lowers it
    first = [r["values"]["critical_speeds_rpm"][0] for r in result.records]
    assert first[2] > first[0] > first[1]
    # resume: nothing is computed again
    again = sw.sweep(tasks, runner, tmp_path, workers=1, progress=lambda p: pytest.fail("a point ran again"))
    assert again.status == result.status and len((tmp_path / "index.jsonl").read_text().splitlines()) == 4


def test_a_bad_parameter_path_is_refused_naming_it(tmp_path):
    toml = to_toml(TINY)
    runner = CampbellPoint(toml, CAMPBELL_RPM, 4)
    with pytest.raises(sw.SweepError, match=r"'bearing\.0\.kxx'.*has no 'kxx'; allowed: .*kvv"):
        sw.sweep([{"bearing.0.kxx": 1e7}], runner, tmp_path / "a", workers=1)
    assert not (tmp_path / "a").exists()  # refused before the folder is made or any point runs
    with pytest.raises(sw.SweepError, match=r"'bearing\.7\.kvv'.*2 entries.*0\.\.1"):
        apply_changes(toml, {"bearing.7.kvv": 1e7})
    with pytest.raises(sw.SweepError, match=r"'disc\.0\.mass' = 'heavy'.*a number"):
        apply_changes(toml, {"disc.0.mass": "heavy"})
    with pytest.raises(sw.SweepError, match=r"'disc\.1' names a table"):
        apply_changes(toml, {"disc.1": 3.0})
    with pytest.raises(sw.SweepError, match="non-empty list"):
        grid_tasks({"disc.1.mass": []})


def poincare_runner():
    return PoincarePoint(to_toml(TINY), node=3, dof="v", t_end=0.06, h=1e-4, skip=0.5, start="equilibrium", compile=False)


def test_a_poincare_sweep_equals_the_direct_diagram_and_resumes(tmp_path):
    from rotorgen.runtime.studies import bifurcation_diagram as bd

    rpm = [1500.0, 3000.0, 4500.0]
    result = sw.sweep(speed_tasks(rpm), poincare_runner(), tmp_path / "sweep", workers=1)
    direct = bd.speed_sweep(TINY, np.asarray(rpm) / RPM_PER_RAD_S, 3, "v", t_end=0.06, h=1e-4, skip=0.5, continuation=False,
                            workers=1, compile=False)
    assert result.status == ("done",) * 3 and direct.status == ("completed",) * 3
    for k in range(3):
        arrays = result.arrays(k)
        assert len(arrays["samples"]) >= 1 and np.array_equal(arrays["samples"], direct.samples[k])
        assert np.array_equal(arrays["q_end"], direct.q_end[k]) and result.records[k]["values"]["period_s"] == direct.periods[k]
    again = sw.sweep(speed_tasks(rpm), poincare_runner(), tmp_path / "sweep", workers=1,
                     progress=lambda p: pytest.fail("a point ran again"))
    assert again.status == result.status
    # the diagram's independent mode through the sweep: the same samples, resumable from its folder
    through = bd.speed_sweep(TINY, np.asarray(rpm) / RPM_PER_RAD_S, 3, "v", t_end=0.06, h=1e-4, skip=0.5, continuation=False,
                             compile=False, workers=1, results_path=tmp_path / "diagram")
    assert through.status == direct.status and all(np.array_equal(a, b) for a, b in zip(through.samples, direct.samples))
    assert np.array_equal(through.q_end, direct.q_end)
    lines = (tmp_path / "diagram" / "index.jsonl").read_text()
    bd.speed_sweep(TINY, np.asarray(rpm) / RPM_PER_RAD_S, 3, "v", t_end=0.06, h=1e-4, skip=0.5, continuation=False,
                   compile=False, workers=1, results_path=tmp_path / "diagram")
    assert (tmp_path / "diagram" / "index.jsonl").read_text() == lines  # nothing recomputed
    both = bd.speed_sweep(TINY, np.asarray(rpm) / RPM_PER_RAD_S, 3, "v", t_end=0.06, h=1e-4, skip=0.5, continuation=False,
                          compile=False, workers=1, down=True, results_path=tmp_path / "diagram")
    assert (tmp_path / "diagram" / "index.jsonl").read_text() == lines  # down the same speeds: still nothing new
    assert all(np.array_equal(a, b) for a, b in zip(both.samples, direct.samples + direct.samples[::-1]))
    with pytest.raises(sw.SweepError, match="speed_rpm"):
        sw.sweep([{"disc.1.mass": 4.0}], poincare_runner(), tmp_path / "nospeed", workers=1)


def test_poincare_and_campbell_points_on_a_dask_cluster_equal_the_serial_run(client, tmp_path):
    tasks = speed_tasks([1500.0, 3000.0, 4500.0])
    same_points(sw.sweep(tasks, poincare_runner(), tmp_path / "p1", workers=1),
                sw.sweep(tasks, poincare_runner(), tmp_path / "p2", scheduler=client))
    grid = grid_tasks({"bearing.1.kww": [2e7, 5e7]})
    campbell = CampbellPoint(to_toml(TINY), CAMPBELL_RPM, 4, changes={"damping.beta": 1e-5})
    same_points(sw.sweep(grid, campbell, tmp_path / "c1", workers=1), sw.sweep(grid, campbell, tmp_path / "c2", scheduler=client))


def test_cli_sweep_finds_a_relative_element_file_and_passes_the_python_opt_in(tmp_path, monkeypatch, capsys,
                                                                               example_element_files):
    """A model naming its element relative to the TOML file is swept from another folder (the workers read the
    model with the path made absolute), and a Python element runs in the points only with --allow-python-elements.
    Expected: the points equal those of the same sweep run from the model's own folder, where the relative path
    resolves either way; the Rayleigh element (no shear) differs from the built-in Timoshenko one."""
    import shutil

    folder = tmp_path / "model"
    shutil.copytree(example_element_files("rayleigh"), folder / "el")
    text = to_toml(TINY)
    assert text.count('element = "timoshenko_shaft"') >= 1
    (folder / "tiny.toml").write_text(text.replace('element = "timoshenko_shaft"', 'element = "el/rayleigh_shaft.element"'))
    (folder / "tiny_py.toml").write_text(text.replace('element = "timoshenko_shaft"', 'element = "el/rayleigh_shaft.py"'))
    (folder / "builtin.toml").write_text(text)

    def points(model, cwd, *extra):
        monkeypatch.chdir(cwd)
        out = tmp_path / f"out-{model}-{cwd.name}"
        status = main(["sweep", str(folder / model), "--speeds-rpm", "2000", "--t-end", "0.02", "--start", "rest",
                       "--workers", "1", "--out", str(out), "--no-plots", *extra])
        assert status == 0, capsys.readouterr().err
        return json.loads((out / "summary.json").read_text())["sweep"]["points"]

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    relative = points("tiny.toml", elsewhere)
    assert relative[0]["status"] == "done" and relative[0]["transient"] == "completed"
    assert relative == points("tiny.toml", folder)
    assert relative != points("builtin.toml", elsewhere)
    assert main(["sweep", str(folder / "tiny_py.toml"), "--speeds-rpm", "2000", "--t-end", "0.02", "--workers", "1",
                 "--out", str(tmp_path / "refused"), "--no-plots"]) == 2
    assert "--allow-python-elements" in capsys.readouterr().err
    assert points("tiny_py.toml", elsewhere, "--allow-python-elements") == relative
