"""Compile latency and cost per point of the periodic-branch functions of the Duffing chain (issue 17), before and after.

Issue 17: "the collocation shooting of the 40-state benchmark chain compiles for 160 s before its first point.
Target: shooting and harmonic-balance functions of the 40-state chain compile in under 10 s", without a dearer
point.  The chain, its branch and the settings are those of benchmarks/continuation_vs_auto.py (20 Gauss–Legendre
steps of degree 4 a period, h_max 0.2, tol 1e-8, Ω from 0.7 to 2.0).

* After: runtime/numerics/shooting.py on runtime/numerics/collocation.py (one step's code mapped over the steps).
* Before: runtime/numerics/shooting.py as it was at ``--before`` (git; default 816fcbb, the last commit with
  CasADi's ``collocation`` integrator and its AD sensitivities), loaded beside the current one in this process.

For each size: each variant's residual and Jacobian compiled from a cold cache of its own (wall seconds, and the
compiler's CPU seconds, which the load of a shared machine inflates less), then ``--repeat`` continuations of the
branch, the two variants alternately (so that both see the same load), medians; and the branches compared: the
points, the folds and branch points (relative difference), the unknowns at every point.  Harmonic balance: the build
(CasADi graphs, no C compiled: the condensed form's AFT and monodromy run in CasADi's virtual machine through
buffered calls) and the first solve, and the cost per point of its continuation without stability.

    .venv/bin/python benchmarks/compile_latency.py                 # 10 and 40 states, about 15 min on a busy 2-core machine
    .venv/bin/python benchmarks/compile_latency.py 10 --repeat 5   # the small one

It writes only under a temporary directory (the compile caches), which it removes.  Results:
benchmarks/RESULTS_continuation.md.
"""

import argparse
import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from continuation_vs_auto import OMEGA_RANGE, HBRun, ShootingRun, chain  # noqa: E402

from rotorgen.runtime.numerics import shooting as after  # noqa: E402

TARGET_COMPILE_S = 10.0
STEPS, H_MAX = 20, 0.2
REPO = Path(__file__).resolve().parent.parent


def before_module(rev):
    """runtime/numerics/shooting.py at git revision ``rev``, imported as a module of its own."""
    source = subprocess.run(["git", "show", f"{rev}:runtime/numerics/shooting.py"], cwd=REPO, check=True,
                            capture_output=True, text=True).stdout
    path = Path(tempfile.mkdtemp(prefix="shooting_before_")) / "shooting_before.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("shooting_before", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def variant(module, ch, cache):
    """The chain's shooting continuation with ``module``'s Shooting, its functions compiled from the cold cache
    ``cache`` (a directory of its own)."""
    os.environ["ROTORGEN_CACHE"] = str(cache)
    return ShootingRun(ch, STEPS, H_MAX, shooting=module.Shooting)


def per_point(run):
    return run.wall / run.points


def compare(a, b):
    """The branches of two variants side by side: points, special points (kind, λ), max relative differences."""
    A, B = a.branch, b.branch
    out = dict(points=(len(A.lam), len(B.lam)))
    sa, sb = [(s.kind, s.lam) for s in A.special], [(s.kind, s.lam) for s in B.special]
    out["special"] = (sa, sb)
    if [k for k, _ in sa] == [k for k, _ in sb]:
        out["special_rel"] = max((abs(x - y) / abs(y) for (_, x), (_, y) in zip(sa, sb)), default=0.0)
    if len(A.lam) == len(B.lam):
        out["lam_rel"] = float(np.max(np.abs(A.lam - B.lam) / np.abs(B.lam)))
        out["u_rel"] = float(np.max(np.abs(A.u - B.u)) / np.max(np.abs(B.u)))
    return out


def harmonic_balance(ch, repeat):
    """Build, first solve and cost per point (no stability) of the condensed harmonic balance, and the build of the
    full one (Hill, AD Jacobian)."""
    t0 = time.perf_counter()
    run = HBRun(ch, 9, 0.06)
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    run.hb.solve(OMEGA_RANGE[0], tol=1e-8)
    first = time.perf_counter() - t0
    for _ in range(repeat):
        run.once(stabilities=(False,))
    r = run.out[False]
    t0 = time.perf_counter()
    HBRun(ch, 9, 0.1, condensed=False)
    return dict(build=build, first=first, per_point=r["wall"] / r["points"], points=r["points"],
                full_build=time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("states", nargs="*", type=int, default=[10, 40])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--before", default="816fcbb", help="git revision of the shooting before (default 816fcbb)")
    args = ap.parse_args()
    old = before_module(args.before)
    tmp = Path(tempfile.mkdtemp(prefix="rotorgen_compile_latency_"))
    print(f"machine: {os.cpu_count()} cores, load average at start {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    rows = []
    try:
        for states in args.states:
            ch = chain(states // 2)
            print(f"\n== {states} states ==", flush=True)
            variants = []
            for name, module in (("after", after), (f"before ({args.before})", old)):
                v = variant(module, ch, tmp / f"{name.split()[0]}{states}")
                v.name = name
                variants.append(v)
                print(f"{name}: CasADi build {v.build:.2f} s, C compile {v.compile:.1f} s wall ({v.compile_cpu:.1f} s "
                      f"compiler CPU; target < {TARGET_COMPILE_S:g} s), load {os.getloadavg()[0]:.2f}", flush=True)
            for _ in range(args.repeat):  # interleaved, so that both see the same load
                for v in variants:
                    v.once()
            for v in variants:
                print(f"{v.name}: {v.points} points, {per_point(v) * 1e3:.1f} ms/point (runs "
                      f"{', '.join(f'{w:.2f}' for w in v.walls)} s), {v.counts['jacobian'] / v.points:.2f} "
                      f"Jacobians and {v.counts['residual'] / v.points:.2f} residuals a point; folds "
                      f"{[f'{f.lam:.10f}' for f in v.branch.points_of('fold')]}", flush=True)
            c = compare(*variants)
            print(f"after against before: points {c['points']}, special points {c['special'][0]} / {c['special'][1]}, "
                  f"max relative difference of the special points {c.get('special_rel', float('nan')):.1e}, of λ "
                  f"{c.get('lam_rel', float('nan')):.1e}, of the unknowns {c.get('u_rel', float('nan')):.1e}; load "
                  f"{os.getloadavg()[0]:.2f}", flush=True)
            hb = harmonic_balance(ch, args.repeat)
            print(f"condensed harmonic balance: build {hb['build']:.3f} s, no C compiled (target < {TARGET_COMPILE_S:g} s), "
                  f"first solve {hb['first']:.3f} s, {hb['per_point'] * 1e3:.2f} ms/point over {hb['points']} points; "
                  f"full harmonic balance (AD Jacobian, Hill) build {hb['full_build']:.2f} s", flush=True)
            rows.append((states, variants, c, hb))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"\nload average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print("\n| states | shooting C compile s, after / before (compiler CPU s) | target | ms/point after / before | "
          "ratio | max rel. Δ special points / unknowns | condensed HB build s / first solve s / ms/point |")
    print("|---:|---|---:|---|---:|---|---|")
    for states, (a, b), c, hb in rows:
        print(f"| {states} | {a.compile:.1f} / {b.compile:.1f} ({a.compile_cpu:.1f} / {b.compile_cpu:.1f}) | "
              f"< {TARGET_COMPILE_S:g} | {per_point(a) * 1e3:.1f} / {per_point(b) * 1e3:.1f} | "
              f"{per_point(b) / per_point(a):.2f} | {c.get('special_rel', float('nan')):.1e} / "
              f"{c.get('u_rel', float('nan')):.1e} | {hb['build']:.3f} / {hb['first']:.3f} / {hb['per_point'] * 1e3:.2f} |")


if __name__ == "__main__":
    sys.exit(main())
