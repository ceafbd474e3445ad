"""Sweep scaling: speed-up from 1 to 2 Dask workers, and where a point's time goes, in one run.

    python benchmarks/sweep_scaling.py [--tasks 8] [--t-end 1.0] [--vm | --compiled]

Tasks: transients of the bundled turbocharger (seal and two ball bearings, 20 DOFs), Newmark, h = 1e-4 s,
``--t-end`` s each, at ``--tasks`` speeds from 1000 to 8000 rpm, run as ``rotorgen sweep`` runs them
(:class:`TransientPoint`, ``compile="auto"``: compiled, once for the sweep, when its steps in all exceed 50,000;
``--vm`` CasADi's virtual machine, ``--compiled`` always compiled).  The sweep's one compile is done before the
clock and printed on its own.  Each sweep is run three ways: in this process (``workers=1``), on a LocalCluster
of 1 worker process and of 2 (started before the clock, start-up printed on its own): the speed-up is
T(1 worker) / T(2 workers).  Per point: its wall time, the CPU time of the thread that ran it ("task CPU": it
grows where two points slow each other down, through the shared cache or memory) and of its whole process (the
worker's other threads too: event loop, heartbeats), and its blocks redone in the virtual machine (retries).
The overhead per point is measured twice: with empty tasks (a point's scheduler round trip and index line with
fsync, when the task does nothing) and as (wall time × workers − Σ task time) / tasks of the real sweep, which
includes load imbalance (the last point to start has nothing to balance it); "balance bound" is the wall time
no order can beat on 2 workers, max(Σ task time / 2, the longest point).
"""

import argparse
import multiprocessing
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
    """A runner that also reports the CPU seconds its task's thread and its whole process got (``describe`` and
    ``cost`` as the runner's, ``prepare`` keeping the wrapper)."""

    def __init__(self, run_one):
        self.run_one = run_one

    def describe(self):
        return self.run_one.describe()

    def cost(self, params):
        return self.run_one.cost(params)

    def prepare(self, tasks, cache):
        return CpuTimed(self.run_one.prepare(tasks, cache))

    def __call__(self, params, cache):
        thread, process = time.thread_time(), time.process_time()
        out = self.run_one(params, cache)
        return {**out, "thread_cpu_s": time.thread_time() - thread, "process_cpu_s": time.process_time() - process}


def timed(tasks, run_one, scheduler=None, workers=1):
    """(wall s, Σ task wall s, Σ task-thread CPU s, Σ process CPU s, per-point records in task order)."""
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        result = sw.sweep(tasks, run_one, Path(folder) / "sweep", scheduler=scheduler, workers=workers)
        wall = time.perf_counter() - start
    assert result.status == ("done",) * len(tasks), result.errors
    values = [r["values"] for r in result.records]
    work = sum(r["wall_time_s"] for r in result.records)
    return wall, work, sum(v.get("thread_cpu_s", 0.0) for v in values), sum(v.get("process_cpu_s", 0.0) for v in values), \
        result.records


_cache = None  # a plain pool process's WorkerCache


def _pool_point(job):
    global _cache
    runner, params = job
    _cache = _cache or sw.WorkerCache()
    clock = time.perf_counter()
    out = runner(params, _cache)
    return {"wall_time_s": time.perf_counter() - clock, "values": out}


def _warm(_):
    import rotorgen.runtime.studies.tasks  # noqa: F401

    return 0


def pooled(tasks, runner):
    """The points on 2 plain processes (multiprocessing, no Dask): what two points side by side cost without a
    scheduler or worker threads, the same figures as ``timed``."""
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        pool.map(_warm, [0, 1])  # the processes started, rotorgen imported, before the clock
        start = time.perf_counter()
        records = pool.map(_pool_point, [(runner, p) for p in tasks], chunksize=1)
        wall = time.perf_counter() - start
    values = [r["values"] for r in records]
    return wall, sum(r["wall_time_s"] for r in records), sum(v["thread_cpu_s"] for v in values), \
        sum(v["process_cpu_s"] for v in values), records


def report(label, n, wall, work, thread, process, records):
    tasks, longest = len(records), max(r["wall_time_s"] for r in records)
    print(f"  {label:22s} {wall:7.2f} s   task {work / tasks:.3f} s each, task CPU {thread / tasks:.3f} s "
          f"(CPU/wall {thread / work:.2f}), process CPU {process / tasks:.3f} s; "
          f"overhead {(wall * n - work) / tasks * 1e3:.0f} ms a task; balance bound {max(work / n, longest):.2f} s")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=8)
    parser.add_argument("--t-end", type=float, default=1.0)
    parser.add_argument("--empty", type=int, default=200, help="number of empty tasks for the overhead")
    how = parser.add_mutually_exclusive_group()
    how.add_argument("--vm", action="store_const", dest="compile", const=False, default="auto",
                     help="CasADi's virtual machine (default: as rotorgen sweep, compile='auto')")
    how.add_argument("--compiled", action="store_const", dest="compile", const=True, help="always compiled")
    args = parser.parse_args()
    point = TransientPoint(bundled_example().read_text(), args.t_end, 1e-4, "newmark", compile=args.compile)
    tasks = speed_tasks([1000.0 + 7000.0 * k / max(args.tasks - 1, 1) for k in range(args.tasks)])
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} (shared with other jobs)")
    start = time.perf_counter()
    runner = CpuTimed(point.prepare(tasks, sw.WorkerCache()))  # the sweep's one compile, before the clock
    kind = "compiled" if runner.run_one.compile else "VM"
    print(f"{args.tasks} transients of the turbocharger, {args.t_end:g} s each ({int(round(args.t_end / 1e-4))} Newmark "
          f"steps, {kind}); prepared (System, step{' compiled' if runner.run_one.compile else ''}) in "
          f"{time.perf_counter() - start:.2f} s")

    serial = timed(tasks, runner)
    report("in this process", 1, *serial)
    print("    per point (rpm: wall s, task CPU s, retries): " + "; ".join(
        f"{p['speed_rpm']:.0f}: {r['wall_time_s']:.2f}, {r['values']['thread_cpu_s']:.2f}, {r['values']['retries']}"
        for p, r in zip(tasks, serial[4])))
    report("2 plain processes", 2, *pooled(tasks, runner))
    walls = {}
    for n in (1, 2):
        start = time.perf_counter()
        cluster = sw.local_cluster(n)  # the sweep's own (no profiler in the workers)
        client = distributed.Client(cluster)
        started = time.perf_counter() - start
        client_cpu = time.process_time()
        walls[n], work, thread, process, records = timed(tasks, runner, client)
        client_cpu = time.process_time() - client_cpu
        report(f"Dask, {n} worker{'s' if n > 1 else ''}", n, walls[n], work, thread, process, records)
        print(f"    cluster start-up {started:.2f} s; this process (client and scheduler) used {client_cpu:.2f} s of CPU "
              f"({client_cpu / walls[n]:.2f} of a core)")
        if n == 2:
            empty_wall = timed([{"k": k} for k in range(args.empty)], empty, client)[0]
            print(f"  Dask, 2 workers, {args.empty} empty tasks: {empty_wall:.2f} s, {empty_wall / args.empty * 1e3:.1f} ms per task "
                  f"({100 * empty_wall / args.empty / (work / args.tasks):.2f} % of a transient task)")
        client.close()
        cluster.close()
    print(f"speed-up 1 -> 2 workers: {walls[1] / walls[2]:.2f} (target >= 1.8, ideal 2); 2 workers vs this process: "
          f"{serial[0] / walls[2]:.2f}; load average now {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
