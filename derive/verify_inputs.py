"""The inputs of :mod:`.verify`: the user's matrices from a file and the parameter values of a numeric comparison.

Loaders: :func:`load_python` (runs a Python file, see its warning), :func:`load_text` (the restricted format of
:mod:`.textmatrix`, never run) and :func:`load_numeric` (MatrixMarket or CSV, headers checked before any
allocation).  Input errors raise :class:`VerifyInputError`.
"""

import math
import runpy

import numpy as np
import sympy as sp

from rotorgen.runtime.model.element_data import DATA_SUFFIX
from rotorgen.runtime.model.element_text import MAX_MATRIX_SIZE, read_text_file

from . import section
from .textmatrix import MatrixFileError, load_matrix_text

SECTION_KEYS = ("D_o", "D_i", "G_shear", "kappa", "nu")


class VerifyInputError(ValueError):
    """Input that cannot be verified; the message names the input, the value and what is allowed."""


# ---------------------------------------------------------------- loaders


def load_python(path, names=("M", "G", "K", "C", "K_Omega_dot", "K_Omega2")):
    """Run the Python file ``path`` and take the matrices it defines under ``names``.

    WARNING: the file is executed (``runpy.run_path``) with the user's rights; use it only on
    files you wrote or trust.  For files from elsewhere use the text format (:func:`load_text`),
    which is parsed without evaluation.  Values may be SymPy matrices or NumPy arrays.
    """
    read_input(path, "python input")  # a regular UTF-8 file of sane size: a FIFO or device would block runpy
    namespace = runpy.run_path(str(path), run_name="__rotorgen_verify__")
    found = {}
    for name in names:
        value = namespace.get(name)
        if isinstance(value, sp.MatrixBase):
            found[name] = sp.Matrix(value)
        elif isinstance(value, np.ndarray):
            found[name] = value.astype(float)
    if not found:
        raise VerifyInputError(f"python input {path}: defines none of the matrices {', '.join(names)} (as sympy.Matrix or numpy array)")
    return found


def load_text(path, reference):
    """Matrices from a text file in the restricted format of :mod:`.textmatrix`, over the reference's symbols."""
    symbols = {p.name: p for p in reference.parameters}
    return dict(load_matrix_text(path, symbols).matrices)


def read_input(path, what):
    """The text of ``path``, refused as an input error unless a regular UTF-8 file within the text limit."""
    try:
        return read_text_file(path)
    except MatrixFileError as exc:
        raise VerifyInputError(f"{what} {exc}") from None


def load_numeric(path, fmt="auto", size=None):
    """One numeric matrix from MatrixMarket (``.mtx``, ``scipy.io.mmread``) or CSV, of shape (size, size) if given.

    CSV rows are separated by newlines and values by commas, semicolons or whitespace; lines
    starting with ``#`` or ``%`` are comments.  Every value must be a finite real number; a MatrixMarket
    header is checked (real, integer or pattern; the declared shape) before anything is allocated.
    """
    fmt = detect_format(path) if fmt == "auto" else fmt
    if fmt not in ("mtx", "csv"):
        raise VerifyInputError(f"numeric input {path}: format {fmt!r}; allowed are mtx and csv")
    text = read_input(path, f"{'MatrixMarket' if fmt == 'mtx' else 'csv'} input")
    matrix = _matrix_market(text, path, size) if fmt == "mtx" else _csv(text, path)
    bad = np.argwhere(~np.isfinite(matrix))
    if bad.size:
        i, j = bad[0]
        raise VerifyInputError(f"numeric input {path}: entry ({i + 1}, {j + 1}) is {matrix[i, j]}; allowed are finite numbers")
    return matrix


def _matrix_market(text, path, size):
    """The matrix of a MatrixMarket text, its header checked first (scipy reads only what passes)."""
    import io

    import scipy.io

    where = f"MatrixMarket input {path}"
    lines = text.splitlines()
    banner = lines[0].split() if lines else []
    if len(banner) != 5 or banner[0].lower() != "%%matrixmarket" or banner[1].lower() != "matrix":
        raise VerifyInputError(f"{where}: line 1 is {(lines or [''])[0][:80]!r}; expected '%%MatrixMarket matrix coordinate|array real|integer|pattern general|symmetric|skew-symmetric'")
    layout, field, symmetry = (b.lower() for b in banner[2:])
    if field not in ("real", "integer", "pattern") or symmetry == "hermitian" or layout not in ("coordinate", "array"):
        raise VerifyInputError(f"{where}: a {layout} {field} {symmetry} matrix; allowed are coordinate or array matrices of real, integer or pattern entries (element matrices are real)")
    lineno, header = next(((k + 1, line.split()) for k, line in enumerate(lines[1:], start=1) if line.strip() and not line.lstrip().startswith("%")), (None, []))
    count = 3 if layout == "coordinate" else 2
    if len(header) != count or not all(x.isdigit() and len(x) <= 9 for x in header):
        raise VerifyInputError(f"{where}, line {lineno}: size line {' '.join(header)!r}; expected {'rows columns entries' if count == 3 else 'rows columns'} as integers")
    rows, cols = int(header[0]), int(header[1])
    expected = (size, size) if size is not None else None
    if (expected and (rows, cols) != expected) or rows > MAX_MATRIX_SIZE or cols > MAX_MATRIX_SIZE:
        allowed = f"the element's {size}×{size}" if expected else f"at most {MAX_MATRIX_SIZE}×{MAX_MATRIX_SIZE}"
        raise VerifyInputError(f"{where}, line {lineno}: declares a {rows}×{cols} matrix; allowed is {allowed}")
    if count == 3 and int(header[2]) > rows * cols:
        raise VerifyInputError(f"{where}, line {lineno}: declares {int(header[2])} entries in a {rows}×{cols} matrix")
    try:
        data = scipy.io.mmread(io.StringIO(text))
    except (ValueError, IndexError, OverflowError) as exc:
        raise VerifyInputError(f"{where}: not readable as declared ({exc})") from None
    data = data.toarray() if hasattr(data, "toarray") else np.asarray(data)
    return np.asarray(data, dtype=float)


def _csv(text, path):
    rows = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped[0] in "#%":
            continue
        row = []
        for column, item in enumerate(stripped.replace(",", " ").replace(";", " ").split(), start=1):
            try:
                row.append(float(item))
            except ValueError:
                raise VerifyInputError(
                    f"csv input {path}, line {lineno} (matrix row {len(rows) + 1}), column {column}: {item[:40]!r} is not a number; "
                    "allowed are numbers separated by , ; or spaces") from None
        rows.append(row)
    if not rows:
        raise VerifyInputError(f"csv input {path}: no rows of numbers")
    widths = {len(r) for r in rows}
    if len(widths) != 1:
        raise VerifyInputError(f"csv input {path}: rows of different lengths {sorted(widths)}; a matrix needs equal rows")
    return np.array(rows, dtype=float)


def detect_format(path):
    """``python``, ``text``, ``mtx`` or ``csv`` from the file name's ending."""
    name = str(path).lower()
    for ending, fmt in ((".py", "python"), (".mtx", "mtx"), (".csv", "csv"), (".txt", "text"), (DATA_SUFFIX, "text")):
        if name.endswith(ending):
            return fmt
    raise VerifyInputError(f"input {path}: cannot tell the format from its name; give one of python, text, mtx, csv")


# ---------------------------------------------------------------- parameter values

# The range of each parameter value a numeric comparison accepts: (low, low included, high, high included, meaning).
VALUE_RANGES = {
    "L": (0, False, math.inf, False, "the element length (m)"),
    "rho": (0, False, math.inf, False, "the density (kg/m³)"),
    "A": (0, False, math.inf, False, "the cross-section area (m²)"),
    "I_d": (0, False, math.inf, False, "the diametral second moment of area (m⁴)"),
    "I_p": (0, False, math.inf, False, "the polar second moment of area (m⁴)"),
    "E": (0, False, math.inf, False, "Young's modulus (Pa)"),
    "Phi": (0, True, math.inf, False, "the shear parameter"),
    "D_o": (0, False, math.inf, False, "the outer diameter (m)"),
    "D_i": (0, True, math.inf, False, "the inner diameter (m)"),
    "G_shear": (0, False, math.inf, False, "the shear modulus (Pa)"),
    "kappa": (0, False, math.inf, False, "the shear coefficient"),
    "nu": (-1, False, 0.5, True, "Poisson's ratio"),
    "m_d": (0, False, math.inf, False, "the disc mass (kg)"),
    "J_d": (0, False, math.inf, False, "the disc's diametral moment of inertia (kg·m²)"),
    "J_p": (0, True, math.inf, False, "the disc's polar moment of inertia (kg·m²)"),
    "e_u": (0, True, math.inf, False, "the unbalance eccentricity (m)"),
}


def check_values(values, source="parameter values"):
    """Refuse (VerifyInputError naming ``source``, e.g. the option) a value that is not finite or out of its range
    (:data:`VALUE_RANGES`; other names need only be finite); ``values`` is returned."""
    for name, value in values.items():
        if not math.isfinite(value):
            raise VerifyInputError(f"{source}: {name} = {value}; allowed are finite numbers")
        if name in VALUE_RANGES:
            low, low_in, high, high_in, meaning = VALUE_RANGES[name]
            if not ((value >= low if low_in else value > low) and (value <= high if high_in else value < high)):
                allowed = f"{name} {'>=' if low_in else '>'} {low:g}" + ("" if high == math.inf else f" and {'<=' if high_in else '<'} {high:g}")
                raise VerifyInputError(f"{source}: {name} = {value:g} ({meaning}); allowed is {allowed}")
    if "D_i" in values and "D_o" in values and not values["D_i"] < values["D_o"]:
        raise VerifyInputError(f"{source}: D_i = {values['D_i']:g} is not less than D_o = {values['D_o']:g}; allowed is D_i < D_o")
    return values


def parameter_values(values, reference):
    """Numeric values of the reference's parameters from element or section values.

    ``values`` (dict name -> float) holds the element parameters themselves (for the shaft
    ``L, rho, A, I_d, I_p, E, Phi``) or, for a hollow circular section, ``D_o`` (and ``D_i``,
    default 0) with ``G_shear`` and ``kappa`` or ``nu`` (κ then from Hutchinson 2001), from which
    A, I_d, I_p = 2 I_d and Φ = 12 E I_d/(κ G A L²) follow (:mod:`.section`).  Gravity
    components default to 0.  Returns a dict name -> float over the reference's parameters.
    """
    check_values(values)
    known = {p.name for p in reference.parameters}
    unknown = set(values) - known - set(SECTION_KEYS)
    if unknown:
        raise VerifyInputError(f"parameter values: unknown names {sorted(unknown)}; allowed are {sorted(known | set(SECTION_KEYS))}")
    out = {k: float(v) for k, v in values.items() if k in known}
    for g in ("g_v", "g_w"):
        if g in known:
            out.setdefault(g, 0.0)
    if "D_o" in values:
        subs = {section.D_o: values["D_o"], section.D_i: values.get("D_i", 0.0)}
        out.setdefault("A", float(section.area().subs(subs)))
        out.setdefault("I_d", float(section.second_moment().subs(subs)))
        out.setdefault("I_p", float(section.polar_moment().subs(subs)))
        if "Phi" in known and "Phi" not in out:
            if "G_shear" not in values or not ("kappa" in values or "nu" in values):
                raise VerifyInputError("parameter values: Phi needs G_shear and kappa or nu with the section diameters D_o, D_i")
            if "kappa" in values:
                kappa = float(values["kappa"])
            else:
                kappa = float(section.kappa_hutchinson().subs({**subs, section.nu: values["nu"]}))
            missing = [k for k in ("E", "L") if k not in out]
            if missing:
                raise VerifyInputError(f"parameter values: Phi needs {', '.join(missing)}")
            out["Phi"] = 12 * out["E"] * out["I_d"] / (kappa * float(values["G_shear"]) * out["A"] * out["L"] ** 2)
    missing = sorted(known - set(out))
    if missing:
        raise VerifyInputError(f"parameter values: missing {', '.join(missing)} (give them, or D_o, D_i, G_shear, kappa or nu for a circular section)")
    return out
