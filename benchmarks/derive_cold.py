"""Cold `rotorgen derive` in a fresh process: derivation of the built-in elements and their emission.

Target (issue 2): under 10 s on the project's machine (2 cores).  There is no tool a user
would otherwise run for this step (the alternative is deriving by hand), so the benchmark
reports the time of each stage beside the whole command, from one run of N fresh processes.

    python benchmarks/derive_cold.py [N]
"""

import statistics
import subprocess
import sys
import tempfile
import time

TARGET_S = 10.0

STAGES = r"""
import time
t0 = time.perf_counter()
import sympy
t1 = time.perf_counter()
from rotorgen.derive.elements import builtin_models
from rotorgen.derive.lagrange import derive_element
from rotorgen.derive import emit
models = builtin_models()
t2 = time.perf_counter()
elements = [derive_element(m) for m in models]
t3 = time.perf_counter()
files = emit.builtin_files(elements)
t4 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2, t4 - t3)
"""


def main(n=3):
    whole = []
    for _ in range(n):
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "rotorgen.runtime.cli.main", "derive", "--out", out], check=True, capture_output=True)
            whole.append(time.perf_counter() - start)
    stages = [list(map(float, subprocess.run([sys.executable, "-c", STAGES], check=True, capture_output=True, text=True).stdout.split())) for _ in range(n)]
    med = [statistics.median(s[i] for s in stages) for i in range(4)]
    print(f"cold `rotorgen derive` in a fresh process, {n} runs: median {statistics.median(whole):.2f} s "
          f"(min {min(whole):.2f}, max {max(whole):.2f}); target < {TARGET_S:.0f} s: "
          f"{'met' if max(whole) < TARGET_S else 'NOT met'}")
    print(f"  import sympy {med[0]:.2f} s | shape functions {med[1]:.2f} s | Lagrange step {med[2]:.2f} s | CSE + emission {med[3]:.2f} s")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
