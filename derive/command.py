"""``rotorgen derive``: write (or check) the generated element code."""

import time

from .api import derive


def run(energies=None, out=None, check=False, report=print, workers=None):
    """Derive and write, or with ``check`` compare (:func:`rotorgen.derive.api.derive`, in ``workers`` processes),
    saying what was done; returns the exit status (0 ok, 1 stale)."""
    start = time.perf_counter()
    derived = derive(energies, out, check, workers)
    out = derived.out
    if check:
        for item in derived.stale:
            report(f"stale: {item.path}: {item.reason}")
        if derived.stale:
            report(f"{len(derived.stale)} stale file(s) in {out}: run `rotorgen derive{' --energies ' + str(energies) + ' --out ' + str(out) if energies else ''}`")
            return 1
        report(f"{out}: {len(derived.files)} files up to date ({time.perf_counter() - start:.1f} s)")
        return 0
    for path in derived.files:
        report(f"wrote {path}")
    report(f"derived {len(derived.elements)} element model(s) in {time.perf_counter() - start:.1f} s")
    return 0
