"""Throughput of ``rotorgen whirl`` on the bundled turbocharger (issue 17): seconds a point, points, total time,
beside the targets (≤ 1 s a point, the command under 5 minutes), with the time split into the harmonic-balance
corrector, the Floquet multipliers (Lawson monodromy: the force Jacobians at the stage times, and the product of the
step maps), the shooting that confirms the special points, and the rest (Python, files).

The command runs in this process (``rotorgen.runtime.cli.main.main``), its functions timed by wrappers that add up
their wall time (nested calls are counted once, in the innermost timer).  ``--base DIR`` also runs the same command
from another copy of the package (``DIR`` on PYTHONPATH, e.g. the main branch's ``git archive`` laid out as the
package), alternately with this one, ``--repeat`` times each, so that both see the same load; the branches' speeds
and largest multipliers are compared point by point.

Run:  python benchmarks/whirl_throughput.py [--speeds-rpm [START]:END] [--max-points N] [--base DIR] [--repeat K]
Results: benchmarks/RESULTS_floquet.md, section "throughput of rotorgen whirl".
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

TARGET_POINT_S, TARGET_TOTAL_S = 1.0, 300.0
#: (module, class or None, function, bucket): the functions timed.
TIMED = [
    ("rotorgen.runtime.numerics.lawson_monodromy", "LawsonMonodromy", "stage_jacobians", "Floquet: force Jacobians"),
    # _lawson: the base's steps and product together (on this branch only the calls of _steps and _monodromy_of)
    ("rotorgen.runtime.numerics.lawson_monodromy", "LawsonMonodromy", "_lawson", "Floquet: Lawson steps and product"),
    ("rotorgen.runtime.numerics.lawson_monodromy", "LawsonMonodromy", "_steps", "Floquet: Lawson steps' maps"),
    ("rotorgen.runtime.numerics.lawson_monodromy", "LawsonMonodromy", "_monodromy_of", "Floquet: Lawson product"),
    ("rotorgen.runtime.numerics.hb_limit_cycles", "CondensedLimitCycles", "evaluate", "HB corrector (G, G_u)"),
    ("rotorgen.runtime.numerics.shooting", "Shooting", "_call", "shooting (confirmation)"),
    ("rotorgen.runtime.api.result", "Result", "to_netcdf", "results files"),
]


def timed_run(argv):
    """Run ``rotorgen whirl argv`` here with the timers; (buckets in s, total s, summary dict)."""
    import importlib

    buckets, stack = {}, []

    def wrap(fn, bucket):
        def inner(*a, **k):
            t0 = time.process_time()
            stack.append(0.0)
            try:
                return fn(*a, **k)
            finally:
                dt = time.process_time() - t0
                nested = stack.pop()
                buckets[bucket] = buckets.get(bucket, 0.0) + dt - nested
                if stack:
                    stack[-1] += dt
        return inner

    for module, cls, name, bucket in TIMED:
        owner = importlib.import_module(module)
        owner = getattr(owner, cls) if cls else owner
        if hasattr(owner, name):
            setattr(owner, name, wrap(getattr(owner, name), bucket))
    from rotorgen.runtime.cli.main import main

    out = tempfile.mkdtemp(prefix="whirl-throughput-")
    t0, c0 = time.perf_counter(), time.process_time()
    main(["whirl", "--out", out, "--no-plots", *argv])
    total, cpu = time.perf_counter() - t0, time.process_time() - c0
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)["whirl"]
    summary["instructions"] = force_instructions()
    return buckets, total, cpu, summary


def force_instructions():
    """SX instructions of the harmonic balance's nonlinear forces with their Jacobians (the averaged ball contacts
    and the seal, the function the Lawson stage times and the shooting evaluate), on the bundled turbocharger."""
    import casadi as ca
    import rotorgen.examples
    from rotorgen.runtime.model.toml_io import load
    from rotorgen.runtime.nonlinear.whirl import autonomous_hb
    from rotorgen.runtime.numerics.hb_structured import with_jacobians

    rotor = load(os.path.join(rotorgen.examples.__path__[0], "turbocharger.toml"))
    hb = autonomous_hb(rotor, 5).cycles.hb
    f = with_jacobians(hb.f_nl, hb.m, hb.f_nl.name_in(), ca.SX)
    x = f.sx_in()
    return ca.Function("dense", x, [ca.densify(o) for o in f.call(x)]).n_instructions()  # as the stage times call it


def report(label, buckets, total, cpu, summary):
    """The figures of one run: wall and CPU time, a point and in all, beside the targets; the CPU time by bucket
    (on a shared machine the CPU time is the figure to compare: the wall time is the CPU time over the share of a
    core the process got)."""
    points = summary["points"]
    n = len(points)
    print(f"\n{label}: {n} points in {total:.1f} s wall, {cpu:.1f} s CPU: {total / max(n, 1):.2f} s wall and "
          f"{cpu / max(n, 1):.2f} s CPU a point (target ≤ {TARGET_POINT_S:g}); total {total:.0f} s wall (target < "
          f"{TARGET_TOTAL_S:.0f}); status {summary['status']}: {summary['message']}", flush=True)
    rest = cpu - sum(buckets.values())
    for k, v in sorted(buckets.items(), key=lambda kv: -kv[1]) + [("the rest (Python, equilibria, start)", rest)]:
        print(f"  {k:40s} {v:8.1f} s CPU  {v / max(n, 1):6.2f} s a point  {100 * v / cpu:5.1f} %")
    for c in summary.get("checks", []):
        print(f"  shooting: {c['status']}: {c['message']} ({c['seconds']:.0f} s)")
    for sp in summary.get("special", []):
        print(f"  special point: {sp}")
    print(f"  speeds {points[0]['speed_rpm']:.0f} … {max(p['speed_rpm'] for p in points):.0f} rpm; the forces with "
          f"their Jacobians {summary['instructions']:,} SX instructions")


def compare(a, b):
    """The largest differences of speed (rpm) and of the largest multiplier modulus at the common points."""
    pa, pb = a["points"], b["points"]
    k = min(len(pa), len(pb))
    ds = max(abs(x["speed_rpm"] - y["speed_rpm"]) for x, y in zip(pa[:k], pb[:k]))
    dm = max(abs(x["max_multiplier_modulus"] - y["max_multiplier_modulus"]) for x, y in zip(pa[:k], pb[:k]))
    return k, ds, dm


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds-rpm", default=None)
    ap.add_argument("--max-points", default=None)
    ap.add_argument("--base", default=None, help="a copy of the package to compare with, run alternately")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--no-confirm", action="store_true", help="without the shooting that confirms the special points")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args, rest = ap.parse_known_args()
    argv = rest + ([f"--speeds-rpm={args.speeds_rpm}"] if args.speeds_rpm else []) + \
        (["--max-points", args.max_points] if args.max_points else [])
    if args.child:
        argv += ["--no-confirm"] if args.no_confirm else []
        buckets, total, cpu, summary = timed_run(argv)
        print("RESULT " + json.dumps({"buckets": buckets, "total": total, "cpu": cpu, "summary": summary}))
        return
    runs = [("this branch", None)] + ([("base", args.base)] if args.base else [])
    results = {label: [] for label, _ in runs}
    for _ in range(args.repeat):
        for label, path in runs:
            env = dict(os.environ, **({"PYTHONPATH": path} if path else {}))
            extra = ["--no-confirm"] if args.no_confirm else []
            load = " ".join(f"{x:.2f}" for x in os.getloadavg())
            proc = subprocess.run([sys.executable, __file__, "--child", *argv, *extra], env=env, stdout=subprocess.PIPE,
                                  text=True)  # the command's progress on stderr, passed through
            line = [s for s in proc.stdout.splitlines() if s.startswith("RESULT ")]
            if not line:
                print(f"{label}: failed (exit status {proc.returncode})")
                continue
            r = json.loads(line[0][7:])
            results[label].append(r)
            report(f"{label} (load average at start {load}, at the end "
                   f"{' '.join(f'{x:.2f}' for x in os.getloadavg())})", r["buckets"], r["total"], r["cpu"],
                   r["summary"])
    if args.base and results["this branch"] and results["base"]:
        k, ds, dm = compare(results["this branch"][0]["summary"], results["base"][0]["summary"])
        print(f"\nthe first {k} points: speeds differ by at most {ds:.3g} rpm, the largest |mu| by at most {dm:.2e}")


if __name__ == "__main__":
    main()
