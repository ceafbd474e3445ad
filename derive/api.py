"""The derivation side of the Python API: ``rg.derive`` (energies -> element code) and ``rg.verify`` (a hand-derived
element against the derivation).

The same steps, checks and errors as ``rotorgen derive`` and ``rotorgen verify`` (:mod:`.command`,
:mod:`.verify_cli`, which call these functions).  SymPy loads when they are called (by verify only for symbolic
matrices: a numeric file is compared with the generated code on floats).
"""

import math
from dataclasses import dataclass, field
from pathlib import Path

#: The elements a user's matrices can be verified against.
ELEMENTS = ("timoshenko_shaft", "rigid_disc")
#: The formats of a file of matrices ("auto": from the file name).
FORMATS = ("auto", "python", "text", "mtx", "csv")
#: The limits of the Timoshenko element a comparison can be made in (:data:`.verify_inputs.LIMITS`).
LIMIT_NAMES = ("euler-bernoulli", "rayleigh", "no-rotary-inertia")


@dataclass(frozen=True)
class Derived:
    """What :func:`derive` wrote, or with ``check`` found stale.

    Attributes
    ----------
    out : Path
        the folder.
    files : list of Path
        the files written; with ``check``, the files compared.
    elements : list of ElementMatrices
        the derived elements (:class:`~rotorgen.derive.lagrange.ElementMatrices`: their M, G, K, ... and F as SymPy
        matrices over their parameters).
    stale : list
        with ``check``: the files that differ from what would be written (:class:`~rotorgen.derive.emit.Stale`:
        ``path`` and ``reason``); [] when up to date.
    """

    out: Path
    files: list
    elements: list
    stale: list = field(default_factory=list)

    def element_file(self, name):
        """The element data file (``<name>.element``) a model file names as ``element = ...`` for element ``name``.

        Parameters
        ----------
        name : str
            an element model's name (its ``EnergyModel.name``).

        Returns
        -------
        Path

        Raises
        ------
        DerivationError
            for a name that was not derived here.
        """
        from .errors import DerivationError

        names = [el.model.name for el in self.elements]
        if name not in names:
            raise DerivationError(f"element_file: {name!r} was not derived here; derived are {names}")
        return self.out / f"{name}.element"

    def __repr__(self):
        names = ", ".join(el.model.name for el in self.elements)
        if self.stale:
            return f"<Derived {names}: {len(self.stale)} stale file(s) in {self.out}: " + ", ".join(s.path.name for s in self.stale) + ">"
        return f"<Derived {names}: {len(self.files)} files in {self.out}: " + ", ".join(p.name for p in self.files) + ">"


def derive(energies=None, out=None, check=False, workers=1):
    """Derive element matrices from energies by Lagrange's equations and write their code (``rotorgen derive``).

    Parameters
    ----------
    energies : str, Path or sequence of EnergyModel, optional
        a Python file defining ``models()`` (executed: only a file you trust), or the
        :class:`~rotorgen.derive.lagrange.EnergyModel` objects themselves; default the built-in elements.
    out : str or Path, optional
        the folder to write; needed with ``energies`` (default for the built-in elements: the package's
        ``generated/``).  Each element is written twice: ``<name>.py`` and ``<name>.element`` (its data, which a
        model file names); the folder's ``__init__.py`` lists in ``MODULES`` the elements derived into it before
        and these.
    check : bool, optional
        write nothing, and report the files that differ from what would be written.
    workers : int or None, optional
        processes that derive the models side by side, this one included (:mod:`rotorgen.derive.parallel`); None:
        one an idle core (:func:`~rotorgen.derive.parallel.idle_cores`), at most one a model (and one for the
        built-in section functions), as ``rotorgen derive`` does; default 1, all in this process, because the other
        processes are started by ``spawn``, which runs the calling script again in each unless its work is under
        ``if __name__ == "__main__":``.  The files are the same either way.

    Returns
    -------
    Derived

    Raises
    ------
    OptionError
        for ``energies`` without ``out``, or ``workers`` not a positive whole number.
    DerivationError
        for energies that cannot be derived (named).
    """
    from rotorgen.runtime.errors import OptionError

    if energies is not None and out is None:
        raise OptionError("out: energies need an output folder (generated/ holds only the built-in models)")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise OptionError(f"workers = {workers!r}: allowed is a whole number >= 1 (1: derive in this process)")
    out = Path(out) if out is not None else _default_out()
    if energies is None:
        files, elements, earlier = *_builtin_files_and_elements(workers), ()
    else:
        files, elements, earlier = _user_files_and_elements(energies, out, workers)
    from . import emit

    if check:
        return Derived(out, [out / name for name in sorted(files)], elements, emit.check(out, files, elements, earlier))
    return Derived(out, emit.write(files, out), elements)


def _default_out():
    """rotorgen's generated/ folder, where the built-in models' code lives."""
    import rotorgen.generated

    return Path(rotorgen.generated.__file__).parent


#: The built-in models (:func:`rotorgen.derive.elements.builtin_models`), named here to size the workers before
#: SymPy is imported.
BUILTIN_MODELS = ("timoshenko_shaft", "rigid_disc", "tapered_shaft", "axial_load")


def _builtin_files_and_elements(workers):
    """({file: text}, [ElementMatrices]) of generated/: the workers start first (:mod:`.parallel`), and write the
    section functions while this process imports SymPy and builds the models."""
    from .parallel import Workers, derive_all, support_files, worker_count

    with Workers(worker_count(workers, len(BUILTIN_MODELS) + 1)) as pool:
        support = pool.submit(support_files)
        from . import emit
        from .elements import builtin_models

        elements, emitted = derive_all(builtin_models(), emit.BUILTIN_ORIGIN, False, pool)
        return emit.builtin_files(elements, emitted, support.result()), elements


def _user_files_and_elements(energies, out, workers):
    """({file: text}, [ElementMatrices], earlier) of a user's energies (a file, or EnergyModels), the ``__init__.py``
    listing the ``earlier`` modules derived into ``out`` before too; models that cannot go to another process
    (:func:`.parallel.picklable`) are derived in this one."""
    from . import emit
    from .parallel import Workers, derive_all, picklable, worker_count
    from .user import checked_models, load_models

    earlier = emit.earlier_modules(out)  # a second derive adds to the folder
    if isinstance(energies, (str, Path)):
        models, origin = load_models(energies), f"user energies {Path(energies).name}"
    else:
        models, origin = checked_models(energies, "energies"), "user energies given in Python"
    with Workers(worker_count(workers, len(models)) if picklable(models) else 1) as pool:
        elements, emitted = derive_all(models, origin, True, pool)
    return emit.files_for(elements, origin, earlier, emitted), elements, earlier


def verify(matrices, element="timoshenko_shaft", values=None, rtol=1e-6, format="auto", matrix=None, limit=None):
    """Compare a user's element matrices with the derived ones, entry by entry, in the user's coordinates
    (``rotorgen verify``).

    Where they differ, the coordinate orders and signs within a node are searched for a convention under which they
    are equal, named where it is a published one (Nelson 1980, Friswell et al. 2010, ROSS, Lalanne & Ferraris 1998);
    a mirrored one, G's sign flipped, is named too: it is not ``ok``.  An element of one bending plane (4×4 for the
    shaft) is compared with the matching block.

    Parameters
    ----------
    matrices : str, Path or dict
        a file: Python defining M, G, K (executed: only a file you trust), the restricted text format (never
        executed), or one numeric matrix (MatrixMarket ``.mtx`` or CSV, named by ``matrix``); or a dict
        {"M": ..., "K": ...} of SymPy matrices over the element's symbols or NumPy arrays at ``values``.
    element : {"timoshenko_shaft", "rigid_disc"}, optional
        the reference element.
    values : dict of str to float, optional
        parameter values (``L``, ``rho``, ``E``, ... or the section's ``D_o``, ``D_i``, ``G_shear``, ``nu``): needed
        for numeric matrices; applied exactly to symbolic ones (``{"Phi": 0}``).
    rtol : float, optional
        relative tolerance of a numeric comparison.
    format : {"auto", "python", "text", "mtx", "csv"}, optional
        the file's format; "auto": from its name.
    matrix : str, optional
        the name (M, G, K, ...) of the matrix in a ``.mtx`` or CSV file.
    limit : {"euler-bernoulli", "rayleigh", "no-rotary-inertia"}, optional
        compare in this limit of the Timoshenko element; for symbolic matrices it is implied by the parameters they
        lack (no Φ: Φ = 0; an M without I_d: no rotary inertia), and the report says so.

    Returns
    -------
    VerifyReport
        ``.ok``, ``.status``, ``.entries`` (every entry compared), ``.summaries`` (per matrix), ``.mapping``,
        ``.notes``; its repr is the report ``rotorgen verify`` prints.

    Raises
    ------
    VerifyInputError
        for input that cannot be verified, named with its value and what is allowed.
    """
    from . import verify_inputs as VI

    if element not in ELEMENTS:
        raise VI.VerifyInputError(f"element = {element!r}: allowed are " + ", ".join(map(repr, ELEMENTS)))
    if format not in FORMATS:
        raise VI.VerifyInputError(f"format = {format!r}: allowed are " + ", ".join(map(repr, FORMATS)))
    check_rtol(rtol, "rtol")
    if values is not None:
        values = VI.check_values({k: float(v) for k, v in values.items()}, "values")
    return compare(matrices, element, values, rtol, format, matrix, limit)


def check_rtol(rtol, name):
    """``rtol``, a positive finite number, or VerifyInputError naming ``name``.

    Parameters
    ----------
    rtol : float
    name : str
        the argument or option, for the message.

    Returns
    -------
    float
    """
    from .verify_inputs import VerifyInputError

    if not (isinstance(rtol, (int, float)) and math.isfinite(rtol) and rtol > 0):
        raise VerifyInputError(f"{name} {rtol!r}: allowed is a positive finite number, e.g. 1e-6")
    return rtol


def compare(matrices, element, values, rtol, fmt, matrix, limit=None):
    """:func:`verify` with its arguments checked: read the user's matrices, compare them with the element's generated
    code (``generated/``, kept equal to the derivation by ``rotorgen derive --check``): no derivation, and no SymPy
    for a numeric file.

    Parameters
    ----------
    matrices : str, Path or dict
    element, fmt, matrix, limit : str or None
    values : dict or None
        checked.
    rtol : float
        checked.

    Returns
    -------
    VerifyReport
    """
    from . import verify as V

    reference = V.Reference.from_generated(element)
    user = matrices if isinstance(matrices, dict) else _read(matrices, fmt, matrix, reference)
    return V.verify(user, reference, values=values, rtol=rtol, limit=limit)


def _read(path, fmt, matrix, reference):
    """The matrices of the user's file: a numeric matrix ({name: ndarray}), or those of a Python or text file (SymPy,
    over the reference's symbols)."""
    from . import verify as V
    from . import verify_inputs as VI

    fmt = VI.detect_format(path) if fmt == "auto" else fmt
    if fmt in ("python", "text"):
        from . import verify_exact as VX

        return VX.load_python(path) if fmt == "python" else VX.load_text(path, reference)
    if not matrix:
        raise VI.VerifyInputError(f"{path}: a {fmt} file holds one matrix; name it (M, G, K, ...) with --matrix, in "
                                  "Python with matrix=")
    return {matrix: VI.load_numeric(path, fmt, sizes=V.sizes(reference))}
