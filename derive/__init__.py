"""rotorgen.derive: element matrices from energy expressions (SymPy), their code, and their checks.

Stages: :mod:`.energies` (the paper's Eqs. 1–4 and gravity) -> :mod:`.shape` (interpolation
from the static field equations) -> :mod:`.lagrange` (the general Lagrange step) ->
:mod:`.emit` (code in ``generated/``); :mod:`.verify` compares hand-derived matrices.
The runtime never imports this package.  Names are imported on first use, so that the
command line can load a subcommand's argument definitions without importing SymPy.

The package is callable: ``rotorgen.derive(energies=None, out=None, check=False, workers=1)`` (the Python API's
``rg.derive``) derives and writes element code, :func:`rotorgen.derive.api.derive`.  It is the package
itself that is called, rather than a function of that name at the top level, because a function
``rotorgen.derive`` would hide the package from ``import rotorgen.derive.verify as v`` and every other
lookup of its modules by attribute.
"""

import importlib
import sys
import types

_EXPORTS = {
    "DerivationError": "errors",
    "ElementMatrices": "lagrange",
    "EnergyModel": "lagrange",
    "derive_element": "lagrange",
    "Interpolation": "shape",
    "lumped": "shape",
    "static_shape_functions": "shape",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _CallablePackage(types.ModuleType):
    """This package, which called is :func:`rotorgen.derive.api.derive`."""

    def __call__(self, energies=None, out=None, check=False, workers=1):
        """Derive element matrices from energies and write their code: :func:`rotorgen.derive.api.derive`.

        Parameters
        ----------
        energies : str, Path or sequence of EnergyModel, optional
        out : str or Path, optional
        check : bool, optional
        workers : int or None, optional

        Returns
        -------
        Derived
        """
        from .api import derive

        return derive(energies, out, check, workers)


sys.modules[__name__].__class__ = _CallablePackage
