"""The same timings on two installs of rotorgen in one run, alternating: a change that should not move the numbers
or the speed (issue 13's redesign) measured against the commit before it.

    git worktree add /tmp/before <commit> && python3 -m venv /tmp/before/.venv && /tmp/before/.venv/bin/pip install -e /tmp/before
    python benchmarks/before_after.py /tmp/before/.venv/bin/python .venv/bin/python --rounds 2

Each round runs, in a fresh process per install (its own compile cache, warmed by one untimed run): the bundled
turbocharger's transient, Newmark h = 1e-4 s, 1 s at 1000 rpm from the static equilibrium (5 timed runs), and its
Campbell sweep of 200 speeds 0–30,000 rpm, 8 modes (5 timed runs).  It prints the medians and their ratio.  The
module paths differ between the flat runtime/ of before the redesign and the packages after it; the worker finds
either.
"""

import argparse
import importlib
import json
import os
import subprocess
import sys
import time


def _module(*names):
    for name in names:
        try:
            return importlib.import_module(name)
        except ImportError:
            pass
    raise ImportError(f"none of {names}")


def worker():
    """This install's timings, as one JSON line: {case: [seconds, ...]}."""
    from importlib import resources

    import numpy as np

    toml_io = _module("rotorgen.runtime.model.toml_io", "rotorgen.runtime.model_io")
    integrate = _module("rotorgen.runtime.transient.integrate", "rotorgen.runtime.integrate")
    system = _module("rotorgen.runtime.system.system", "rotorgen.runtime.system")
    assembly = _module("rotorgen.runtime.system.assembly", "rotorgen.runtime.assembly")
    campbell = _module("rotorgen.runtime.linear.campbell", "rotorgen.runtime.campbell")
    rotor = toml_io.load(str(resources.files("rotorgen.examples") / "turbocharger.toml"))
    speed = 1000 * np.pi / 30
    s = system.System(rotor)
    q0 = s.static_equilibrium(speed)

    def transient():
        integrate.run(s, integrate.Scheme("newmark"), 1e-4, 1.0, speed, q0)

    a = assembly.assemble(rotor)
    speeds = np.linspace(0, 30000, 200) * np.pi / 30

    def sweep():
        campbell.campbell(a, speeds, n_modes=8)

    out = {}
    for name, case in (("transient Newmark 1 s, 1000 rpm", transient), ("Campbell 200 speeds", sweep)):
        case()  # compiles, warms
        times = []
        for _ in range(5):
            t0 = time.perf_counter()
            case()
            times.append(time.perf_counter() - t0)
        out[name] = times
    print(json.dumps(out))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", help="the Python of the install before the change")
    parser.add_argument("after", help="the Python of the install after it")
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} cores, load average at start {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    found = {"before": {}, "after": {}}
    for _ in range(args.rounds):
        for name in ("before", "after"):
            env = dict(os.environ, ROTORGEN_CACHE=os.path.join(os.environ.get("TMPDIR", "/tmp"), f"before-after-{name}"),
                       OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
            run = subprocess.run([getattr(args, name), __file__, "x", "x", "--worker"], capture_output=True, text=True,
                                 env=env, check=True)
            for case, times in json.loads(run.stdout.strip().splitlines()[-1]).items():
                found[name].setdefault(case, []).extend(times)
    for case in found["before"]:
        b, a = sorted(found["before"][case]), sorted(found["after"][case])
        mb, ma = b[len(b) // 2], a[len(a) // 2]
        print(f"{case:34s} before {mb * 1e3:8.2f} ms (min {b[0] * 1e3:.2f})   after {ma * 1e3:8.2f} ms "
              f"(min {a[0] * 1e3:.2f})   after / before {ma / mb:.3f}")
    print(f"load average at end {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    if "--worker" in sys.argv:
        worker()
    else:
        main()
