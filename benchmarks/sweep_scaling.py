"""Sweep scaling: speed-up from 1 to 2 Dask workers, and the scheduler's per-task overhead, in one run.

    /tmp/venv/bin/python benchmarks/sweep_scaling.py [--tasks 8] [--t-end 1.0]

Tasks: transients of the bundled turbocharger (seal and two ball bearings, 20 DOFs), Newmark,
h = 1e-4 s, ``--t-end`` s each in CasADi's virtual machine (``compile=False``, so that every task costs
the same and none pays a C compile), at ``--tasks`` speeds from 1000 to 8000 rpm.  Each is run
three ways: in this process (``workers=1``), on a LocalCluster of 1 worker process and of 2.  The
clusters are started before the clock (their start-up is printed on its own): the speed-up is
T(1 worker) / T(2 workers).  The overhead per task is measured twice: with empty tasks (the cost of
a point, scheduler round trip and index line with fsync included, when the task does nothing) and
as (wall time × workers − Σ task time) / tasks of the real sweep.
"""

import argparse
import os
import tempfile
import time
from pathlib import Path

import distributed

from rotorgen.runtime.studies import sweep as sw
from rotorgen.runtime.studies.tasks import TransientPoint, speed_tasks
from rotorgen.runtime.cli.common import bundled_example


def empty(params, cache):
    return {}


class CpuTimed:
    """A runner that also reports the CPU seconds its task got: CPU / wall below 1 means the core was shared."""

    def __init__(self, run_one):
        self.run_one = run_one

    def __call__(self, params, cache):
        cpu = time.process_time()
        out = self.run_one(params, cache)
        return {**out, "cpu_s": time.process_time() - cpu}


def timed(tasks, run_one, scheduler=None, workers=1):
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        result = sw.sweep(tasks, run_one, Path(folder) / "sweep", scheduler=scheduler, workers=workers)
        wall = time.perf_counter() - start
    assert result.status == ("done",) * len(tasks), result.errors
    work = sum(r["wall_time_s"] for r in result.records)
    return wall, work, sum(r["values"].get("cpu_s", 0.0) for r in result.records) / work


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=8)
    parser.add_argument("--t-end", type=float, default=1.0)
    parser.add_argument("--empty", type=int, default=200, help="number of empty tasks for the overhead")
    parser.add_argument("--compiled", action="store_true", help="compiled steps (cache warmed before the clock)")
    args = parser.parse_args()
    runner = CpuTimed(TransientPoint(bundled_example().read_text(), args.t_end, 1e-4, "newmark", compile=args.compiled))
    tasks = speed_tasks([1000.0 + 7000.0 * k / max(args.tasks - 1, 1) for k in range(args.tasks)])
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} (shared with other jobs)")
    print(f"{args.tasks} transients of the turbocharger, {args.t_end:g} s each ({int(round(args.t_end / 1e-4))} Newmark steps, VM)")

    serial, work, share = timed(tasks, runner)
    print(f"  in this process        {serial:7.2f} s   task time {work / args.tasks:.3f} s each (CPU/wall {share:.2f})")
    walls = {}
    for n in (1, 2):
        start = time.perf_counter()
        cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
        client = distributed.Client(cluster)
        started = time.perf_counter() - start
        walls[n], work, share = timed(tasks, runner, client)
        overhead = (walls[n] * n - work) / args.tasks
        print(f"  Dask, {n} worker{'s' if n > 1 else ' '}         {walls[n]:7.2f} s   task time {work / args.tasks:.3f} s each (CPU/wall {share:.2f}); "
              f"overhead {overhead * 1e3:.0f} ms per task ({100 * overhead / (work / args.tasks):.1f} % of a task); "
              f"cluster start-up {started:.2f} s; cores obtained {n * share:.2f}")
        if n == 2:
            empty_wall, _, _ = timed([{"k": k} for k in range(args.empty)], empty, client)
            print(f"  Dask, 2 workers, {args.empty} empty tasks: {empty_wall:.2f} s, {empty_wall / args.empty * 1e3:.1f} ms per task "
                  f"({100 * empty_wall / args.empty / (work / args.tasks):.2f} % of a transient task)")
        client.close()
        cluster.close()
    print(f"speed-up 1 -> 2 workers: {walls[1] / walls[2]:.2f} (ideal 2); 2 workers vs this process: {serial / walls[2]:.2f}")


if __name__ == "__main__":
    main()
