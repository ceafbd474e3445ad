"""First-transient latency and cost per step against the model's size; a changed number compiles nothing.

Model: examples/turbocharger.toml refined by splitting each of its 4 elements into k (k = 1, 2, 4, 8, 16, 32: 4 to
128 elements, 20 to 516 coordinates; benchmarks/transient_speed.py's ``refined``), Newmark h = 1e-4 s at 1000 rpm,
the compile cache empty for each size (a fresh ROTORGEN_CACHE).

For each size:

``first``     wall time of the first ``integrate.run`` of 10 ms, from ``System(rotor)`` to its end: the system, the
              stepper's functions, their C code and its compile (beside it the CPU time of this process and of the
              C compiler: on a loaded machine their sum is what a quiet one would take);
``µs/step``   the compiled block's cost per step, warm: the least of the block calls of three 0.5 s runs (CPU time
              of this process, ``time.process_time``, so that other jobs on the machine count less), of the quick
              build the first run compiles (-O1) and of the optimised one a long run takes up (-O3, compile.Upgradable);
``changed``   the first run of the same rotor with other numbers (disc masses, the ball bearings' Hertz constant,
              the seal's clearance, the unbalance ×1.1) at another speed (2000 rpm) and step (5e-5 s), after the
              first: wall time, and the libraries it compiled (0: the compiled code took the new numbers as inputs).

Both shapes of the step's linear part are measured where the written-out one compiles in reasonable time: looped
(the default above ``stepper.LOOP_ABOVE`` operations) and written out (the default below; the shape of every step
before issue 17, when the whole step was one SX expression with the model's numbers in it; then, moreover, each of
first_check = 1 and 2 compiled a block of its own).  The figures of the issue (before) are printed beside.

Targets (issue 17): the first transient of any model up to 128 elements within 5 s with an empty cache; a changed
number compiles nothing; ≤ 12 µs a Newmark step at 128 elements, the growth from 20 to 516 coordinates linear in n.

Run:  python benchmarks/transient_latency.py [--largest K] [--written-up-to K]     (about 4 minutes on 2 quiet cores)
Results: benchmarks/RESULTS_transient.md, section "First-transient latency".
"""

import argparse
import os
import resource
import sys
import tempfile
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from transient_speed import refined  # noqa: E402

from rotorgen.runtime.model import toml_io  # noqa: E402
from rotorgen.runtime.system.system import System  # noqa: E402
from rotorgen.runtime.transient import integrate  # noqa: E402
from rotorgen.runtime.transient import stepper as stepper_module  # noqa: E402
from rotorgen.runtime.transient.schemes import Scheme  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
RPM = 30 / np.pi
BEFORE = {1: (None, 2.7), 2: (3.1, 3.2), 4: (5.9, 4.7), 8: (12.4, 6.6), 16: (36.8, 11.9), 32: (68.8, 29.0)}  # issue 17


def varied(rotor, factor=1.1):
    """The rotor with other numbers and the same structure."""
    from dataclasses import replace

    scale = lambda x, **names: replace(x, **{k: getattr(x, k) * factor for k in names})  # noqa: E731
    return replace(rotor, discs=tuple(scale(d, mass=1) for d in rotor.discs),
                   bearings=tuple(scale(b, contact_stiffness=1) for b in rotor.bearings),
                   seals=tuple(scale(s, clearance=1) for s in rotor.seals),
                   unbalances=tuple(scale(u, me=1) for u in rotor.unbalances))


def compiler_cpu():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def measure(rotor, looped_above):
    """(first s, compiler CPU s, µs a step, changed s, libraries the changed run compiled, n)."""
    stepper_module.LOOP_ABOVE = looped_above
    cache = tempfile.mkdtemp(prefix="rotorgen-latency-")
    os.environ["ROTORGEN_CACHE"] = cache
    speed = 1000 / RPM
    cc0, t0, cpu0 = compiler_cpu(), time.perf_counter(), time.process_time()
    system = System(rotor)
    integrate.run(system, Scheme("newmark"), 1e-4, 0.01, speed)
    first, cc, cpu = time.perf_counter() - t0, compiler_cpu() - cc0, time.process_time() - cpu0
    stepper = next(iter(system.steppers.values()))
    calls, advance = [], stepper.advance

    def timed(*args, **kw):
        t = time.process_time()
        out = advance(*args, **kw)
        calls.append(time.process_time() - t)
        return out

    stepper.advance = timed
    per_step = []
    for build in ("quick", "optimised"):
        if build == "optimised":
            stepper.optimise(wait=True)  # what a long run takes up after a few seconds
        calls.clear()
        for _ in range(3):
            integrate.run(system, Scheme("newmark"), 1e-4, 0.5, speed, output_every=100)
        per_step.append(min(calls) / stepper.block_size * 1e6)
    libraries = len(os.listdir(cache))
    t0 = time.perf_counter()
    integrate.run(System(varied(rotor)), Scheme("newmark"), 5e-5, 0.01, 2000 / RPM)
    changed = time.perf_counter() - t0
    return first, cc, cpu, per_step, changed, (len(os.listdir(cache)) - libraries) // 2, system.n, stepper.looped


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--largest", type=int, default=32, help="largest split factor k (4k elements)")
    parser.add_argument("--written-up-to", type=int, default=8, help="largest k measured written out too")
    args = parser.parse_args()
    base = toml_io.load(os.path.join(HERE, "..", "examples", "turbocharger.toml"))
    print(f"load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}; "
          f"LOOP_ABOVE = {stepper_module.LOOP_ABOVE} operations")
    print("| elements (DOF) | shape | first run s (CPU s: this process + the compiler) | µs/step warm, quick / optimised "
          "build | changed numbers: first run s, "
          "compiles | before: first run s | before: µs/step |")
    print("|---|---|---|---|---|---|---|")
    default = stepper_module.LOOP_ABOVE
    k = 1
    while k <= args.largest:
        rotor = refined(base, k) if k > 1 else base
        looped_by_default = stepper_module.linear_operations(System(rotor)) > default
        # the written-out shape beside the looped default, where it compiles in reasonable time
        for above in [default] + ([10**12] if looped_by_default and k <= args.written_up_to else []):
            first, cc, cpu, per_step, changed, compiles, n, looped = measure(rotor, above)
            before = BEFORE.get(k, (None, None))
            print(f"| {4 * k} ({n}) | {'looped' if looped else 'written out'} | {first:.1f} ({cpu:.1f} + {cc:.1f}) | "
                  f"{per_step[0]:.1f} / {per_step[1]:.1f} | "
                  f"{changed:.2f}, {compiles} | {'—' if before[0] is None else before[0]} | {before[1]} |", flush=True)
        k *= 2
    stepper_module.LOOP_ABOVE = default
    print(f"load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
