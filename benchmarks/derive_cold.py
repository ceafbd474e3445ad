"""Cold `rotorgen derive` in a fresh process: derivation of the built-in elements and their emission.

Target (issue 17): a median of at most 5 s on the project's machine (2 cores); issue 2's was 10 s.  There is no tool
a user would otherwise run for this step (the alternative is deriving by hand), so the alternative measured in the
same run is rotorgen's own serial derivation (``--workers 1``, every model in one process, the path before issue
17), alternating with two processes (``--workers 2``, what the default chooses on an idle machine of two cores; on a
busy one it chooses fewer), and with ``--before PYTHON`` an install of an earlier commit as well (``benchmarks/before_after.py`` says how to install one).  The accuracy of each is that of
its files: byte-identical to the committed ``generated/`` (which ``rotorgen derive --check`` in CI requires).  Then
the stages of the serial derivation in one fresh process, by CPU time: where the time goes.

    python benchmarks/derive_cold.py [N] [--before PYTHON]

The machine's load (``os.getloadavg``) is printed beside the figures: on a shared machine they are not those of a
quiet one.
"""

import argparse
import filecmp
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 5.0
GENERATED = Path(__file__).resolve().parents[1] / "generated"

STAGES = r"""
import time
clock = time.process_time
t0 = clock()
import sympy
t1 = clock()
from rotorgen.derive.elements import builtin_models
from rotorgen.derive.lagrange import derive_element
from rotorgen.derive import emit
models = builtin_models()
t2 = clock()
print("import SymPy", t1 - t0)
print("shape functions (with the rest of the import)", t2 - t1)
elements = []
for m in models:
    a = clock(); elements.append(derive_element(m)); b = clock()
    text = emit.element_source(elements[-1], "benchmark"); c = clock()
    print(f"Lagrange step {m.name}", b - a)
    print(f"CSE + emission {m.name}", c - b)
a = clock(); emit.section_source(); print("section functions", clock() - a)
"""


def _load():
    return "load average {:.1f}, {:.1f}, {:.1f}".format(*os.getloadavg())


def _cpu():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _run(python, workers):
    """Wall and CPU seconds (of all its processes) of one `rotorgen derive` into a fresh folder, and whether its
    files are generated/'s."""
    with tempfile.TemporaryDirectory() as out:
        argv = [python, "-m", "rotorgen.runtime.cli.main", "derive", "--out", out]
        argv += ["--workers", str(workers)] if workers else []
        start, cpu = time.perf_counter(), _cpu()
        subprocess.run(argv, check=True, capture_output=True)
        wall, cpu = time.perf_counter() - start, _cpu() - cpu
        names = sorted(p.name for p in GENERATED.glob("*.py"))
        same = sorted(p.name for p in Path(out).glob("*.py")) == names and all(
            filecmp.cmp(GENERATED / name, Path(out) / name, shallow=False) for name in names)
    return wall, cpu, same


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("n", nargs="?", type=int, default=3, help="runs of each variant (default 3)")
    parser.add_argument("--before", metavar="PYTHON", help="the Python of an install of an earlier commit")
    args = parser.parse_args(argv)
    variants = {"--workers 2 (two processes)": (sys.executable, 2), "--workers 1 (one process)": (sys.executable, 1)}
    if args.before:
        variants["before (its default)"] = (args.before, None)
    print(f"start: {_load()}")
    walls, cpus = {name: [] for name in variants}, {name: [] for name in variants}
    identical = {name: True for name in variants}
    for _ in range(args.n):  # interleaved: each round runs every variant once, under the same load
        for name, (python, workers) in variants.items():
            wall, cpu, same = _run(python, workers)
            walls[name].append(wall)
            cpus[name].append(cpu)
            identical[name] &= same
    for name, values in walls.items():
        verdict = f"target <= {TARGET_S:.0f} s: {'met' if statistics.median(values) <= TARGET_S else 'NOT met'}"
        print(f"cold `rotorgen derive`, {name}, {args.n} runs: median {statistics.median(values):.2f} s (min "
              f"{min(values):.2f}, max {max(values):.2f}), CPU of all its processes {statistics.median(cpus[name]):.2f} s; "
              f"files identical to generated/: {'yes' if identical[name] else 'NO'}; {verdict}")
    print(f"after the runs: {_load()}")
    print("stages of the serial derivation, CPU seconds in one fresh process:")
    out = subprocess.run([sys.executable, "-c", STAGES], check=True, capture_output=True, text=True).stdout
    for line in out.splitlines():
        name, seconds = line.rsplit(" ", 1)
        print(f"  {name}: {float(seconds):.2f} s")
    print(f"end: {_load()}")


if __name__ == "__main__":
    main()
