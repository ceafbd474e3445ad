"""Rotor models in TOML: :func:`load`, :func:`loads`, :func:`to_toml`, and the checks of :func:`validate`.

The file format
---------------
SI units throughout (m, kg, s, N, Pa, rad); the unit is in the key name where it is not SI
(``speed_rpm``, ``phase_deg``).  Nodes are numbered 0, 1, ... along the shaft: each ``[[shaft]]``
section of ``elements`` equal elements adds that many nodes after its first.  Tables::

    [rotor]                 name = "...", description = "..."                      (optional)
    [gravity]               g = 9.81, direction = "-v"  (one of "+v", "-v", "+w", "-w")
                            or components g_v, g_w (m/s²)                           (optional; none if absent)
    [materials.NAME]        E (Pa), rho (kg/m³), and G (Pa) or nu (one of the two)
    [[shaft]]               length, outer_diameter (m); inner_diameter = 0; material = "steel";
                            elements = 1; kappa = "hutchinson" | "cowper" | number; shear = true;
                            element = "timoshenko_shaft" | "path/to/name.element" (the data file
                            `rotorgen derive --out` writes, relative to this file; a .py module
                            only with allow_python_elements); element_parameters = {P = 1e4}
    [[disc]]                node, and mass (kg), J_d, J_p (kg·m²), or the geometry outer_radius,
                            inner_radius = 0, thickness (m), density (kg/m³); name = ""
    [[unbalance]]           node (a disc's), me (kg·m) or eccentricity (m) with mass (kg, default
                            the disc's), phase_deg = 0 (or phase_rad)
    [[bearing]]             node, type = "linear" | "ball" | a registered kind's (docs/forces.md), name = ""
        linear:             kvv, kww, kvw, kwv (N/m), cvv, cww, cvw, cwv (N·s/m), each 0 if absent
                            (v is the paper's y, w its z; force on v is −(kvv v + kvw w) − ...);
                            tabulated: speed_rpm = [...] (or speed_rad_s) increasing, and each
                            coefficient an array of that length (or a number: constant)
        ball:               n_balls, contact_stiffness (N/m^1.5), clearance, inner_race_radius,
                            outer_race_radius (m); damping = 0 (N·s/m); linear_stiffness (N/m,
                            for the linear analyses); max_deflection (m: the largest ball deflection
                            a transient accepts, its stop otherwise)
    [[seal]]                node, type = "muszynska" (the default); radius, length, clearance (m), pressure_drop (Pa); viscosity =
                            1.5e-5 (m²/s), n = 2.5, b = 0.5, tau0 = 0.49, xi = 0.1, n0 = 0.079,
                            m0 = -0.25, closure = "paper" | "childs"; fluid_density = 1.2
                            (kg/m³, used by "childs" only); name = ""
    [damping]               alpha (1/s), beta (s): C = alpha M + beta K; modal_ratios = [...]
    [node_labels]           0 = "paper node 1", ...

A short example::

    [materials.steel]
    E = 2.1e11
    rho = 7800
    nu = 0.3

    [[shaft]]
    length = 0.5
    outer_diameter = 0.02
    elements = 4

    [[disc]]
    node = 2
    outer_radius = 0.1
    thickness = 0.02
    density = 7800

    [[bearing]]
    node = 0
    type = "linear"
    kvv = 1e7
    kww = 1e7

The disc geometry gives, for a hollow cylinder of radii r_i < r_o and thickness t (Lalanne &
Ferraris, *Rotordynamics Prediction in Engineering*, 2nd ed., the disc's mass and inertias;
any table of mass moments of inertia of a hollow circular cylinder):

    m = ρ π (r_o² − r_i²) t,    J_p = m (r_o² + r_i²) / 2,    J_d = m (3 (r_o² + r_i²) + t²) / 12.

Every bad input raises :class:`ModelError` naming the file, the table, the key, the value and what
is allowed; allowed but implausible values (usually a unit slip) give a
:class:`PlausibilityWarning`.  Python models (the dataclasses of :mod:`rotorgen.runtime.model.rotor`)
are checked by :func:`validate`, which runs the same reader on the model's TOML form, so its
messages use the names of this format.

What is refused
---------------
- Numbers: ``nan``, ``inf`` and ``-inf`` anywhere; outside each key's allowed range (above); and
  outside its *sane bounds*, on the magnitude of a non-zero value, chosen far beyond any real machine
  and narrow enough that no product or quotient the assembly forms overflows or underflows:
  lengths, diameters and radii 1e-6 to 1e3 m; clearances, eccentricities and deflections 1e-9 to 1 m;
  E and G 1e3 to 1e13 Pa; densities 1e-4 to 1e6 kg/m³; masses 1e-6 to 1e6 kg; inertias 1e-18 to
  1e12 kg·m²; stiffnesses up to 1e15 N/m; damping up to 1e12 N·s/m; gravity up to 1e4 m/s²; speeds up
  to 1e7 rpm; phases up to 100 turns; element parameters up to 1e20 (each key's message gives its
  bounds).  The quantities derived from them (element length, area, second moments, Φ, element and
  disc masses and inertias, G from ν) must be finite and positive, and the derived masses,
  inertias and G within the bounds of their keys.
- Consistency: inner diameter or radius below the outer; a ball bearing's outer race radius above
  the inner one, its clearance below the ball's diameter (R − r_i) and below r_i, 3 to 100 balls;
  a seal's clearance below its radius; discs, unbalances, bearings and seals at existing nodes;
  one disc and one bearing per node (two bearings at a node are refused, not combined: a ball
  bearing's contact forces are no coefficients to add, and two linear tables at one node are more
  likely a slip; sum their coefficients in one table); at most 1,000 shaft elements in all (the
  assembly's dense matrices of 4004 DOFs take 128 MB each; node positions then strictly increase:
  an element is at least 1e-6 m long, the shaft at most 1e6 m);
  at most one modal damping ratio per degree of freedom.
- Files (:func:`load`): anything but a regular file (a folder, FIFO, device or socket is refused
  after ``stat``, never opened for reading), more than 1 MiB, not UTF-8 (UTF-16, binary; a UTF-8
  byte order mark is accepted), TOML syntax errors (with line and column), and tables or arrays
  nested more than 8 deep.
"""

import codecs
import os
import re
import stat
from dataclasses import replace
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from rotorgen.runtime.errors import ModelError
from rotorgen.runtime.forces.base import DEFAULT_TYPES, Force
from rotorgen.runtime.model.reader import DEGREE, TABLES, Reader
from rotorgen.runtime.model.rotor import Rotor
from rotorgen.runtime.tables import named, toml_key, toml_pairs, typed_or_si

MAX_MODEL_SIZE = 1 << 20  # bytes of a model file (characters of a text): models take a few kB, long bearing tables more
MAX_NESTING = 8  # levels of tables and arrays in a model document

# --------------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------------


def loads(text, source_name="<string>", base_dir=None, allow_python_elements=False):
    """The Rotor described by TOML ``text``; ``source_name`` names it in messages, ``base_dir``
    (default: the current folder) is where relative element paths start.  ``Rotor.source`` is ``text``
    (without a leading byte order mark).

    A model is data: an element named as a ``.py`` module, which would be executed, is refused unless
    ``allow_python_elements`` (for a file you trust); element data files (``.element``) are read, never run."""
    if not isinstance(text, str):
        raise ModelError(f"{source_name} is {type(text).__name__}; allowed: TOML text, a str (bytes: decode them as UTF-8)")
    if len(text) > MAX_MODEL_SIZE:
        raise ModelError(f"{source_name} is {len(text)} characters long; allowed: at most {MAX_MODEL_SIZE} (1 MiB)")
    text = text.removeprefix("\ufeff")
    doc = _parse(text, source_name)
    _check_nesting(doc, source_name)
    rotor = Reader(source_name, Path.cwd() if base_dir is None else base_dir, allow_python_elements).rotor(doc)
    return replace(rotor, source=text)


def load(path_or_text, allow_python_elements=False):
    """The Rotor of a TOML file (a ``Path``, or a string without ``=`` or a newline), or of TOML text;
    ``allow_python_elements``: see :func:`loads`.

    The file must be a regular file (checked before it is opened: a FIFO or a device is never read) of at
    most 1 MiB in UTF-8 (a byte order mark is accepted)."""
    if isinstance(path_or_text, str) and ("\n" in path_or_text or "=" in path_or_text):
        return loads(path_or_text, allow_python_elements=allow_python_elements)
    path = Path(path_or_text)
    return loads(_read_text(path), str(path_or_text), path.resolve().parent, allow_python_elements)


def _read_text(path):
    """The text of the model file ``path``, or a ModelError naming it."""
    try:
        info = path.stat()
        if not stat.S_ISREG(info.st_mode):
            raise ModelError(f"the model file {path} is {_file_kind(info.st_mode)}; allowed: a regular file")
        if info.st_size > MAX_MODEL_SIZE:
            raise ModelError(f"the model file {path} is {info.st_size} bytes long; allowed: at most {MAX_MODEL_SIZE} (1 MiB)")
        # O_NONBLOCK: should the path have become a FIFO since stat, opening it does not wait for a writer.
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as file:
            now = os.fstat(file.fileno())
            if (now.st_dev, now.st_ino) != (info.st_dev, info.st_ino) or not stat.S_ISREG(now.st_mode):
                raise ModelError(f"the model file {path} changed while it was opened; allowed: a regular file")
            data = file.read(MAX_MODEL_SIZE + 1)
    except OSError as exc:
        raise ModelError(f"cannot read the model file {path}: {exc.strerror}") from None
    if len(data) > MAX_MODEL_SIZE:
        raise ModelError(f"the model file {path} is more than {MAX_MODEL_SIZE} bytes long; allowed: at most {MAX_MODEL_SIZE} (1 MiB)")
    if data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        raise ModelError(f"{path} is not a UTF-8 TOML file: it starts with the byte order mark of UTF-16 (or UTF-32); save it as UTF-8")
    nul = data.find(b"\0")
    if nul >= 0:
        raise ModelError(f"{path} is not a UTF-8 TOML file: it holds a NUL byte at byte {nul} (a binary file, or UTF-16)")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise ModelError(f"{path} is not a UTF-8 TOML file: byte {exc.start} (line {line}) is {data[exc.start]:#04x}, not UTF-8; save it as UTF-8") from None


def _file_kind(mode):
    kinds = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
             (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))
    return next((name for test, name in kinds if test(mode)), "not a regular file")


def _parse(text, source_name):
    """The document (nested dicts) of TOML ``text``, or a ModelError with the line and column."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:  # its message ends "(at line L, column C)"
        raise ModelError(f"{source_name} is not valid TOML: {exc}") from None
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise ModelError(f"{source_name}: arrays or inline tables nested too deeply to read; allowed: at most {MAX_NESTING} levels") from None
    except ValueError as exc:  # an integer literal longer than Python converts (4300 digits)
        digits = re.search(r"\d{4300,}", text)
        if digits is None:
            raise ModelError(f"{source_name} is not valid TOML: {exc}") from None
        line = text.count("\n", 0, digits.start()) + 1
        raise ModelError(f"{source_name}, line {line}: an integer of more than 4300 digits; allowed: numbers within the sane bounds of their keys") from None


def _check_nesting(doc, source_name):
    """Tables and arrays nested at most MAX_NESTING deep (a deeper document is not a model, and
    Python's recursion would fail printing it)."""
    stack = [(doc, ())]
    while stack:
        value, path = stack.pop()
        if len(path) > MAX_NESTING:
            shown = ".".join(map(str, path[:MAX_NESTING]))
            raise ModelError(f"{source_name}: '{shown}…' holds tables or arrays nested more than {MAX_NESTING} deep; "
                             f"allowed: at most {MAX_NESTING} (the format itself needs 3)")
        items = value.items() if isinstance(value, dict) else enumerate(value)
        stack.extend((v, (*path, k)) for k, v in items if isinstance(v, (dict, list)))


def validate(rotor, source="<python>"):
    """Check a Rotor built in Python with the loader's checks; returns it, or raises ModelError.

    Messages name the tables and keys of the TOML format (``[[shaft]] #2`` is ``rotor.sections[1]``;
    see this module's docstring).  Relative element paths start at the current folder.
    """
    # A Rotor built in Python names its element modules in the caller's own code, which assembly imports.
    Reader(source, Path.cwd(), allow_python_elements=True).rotor(_document(rotor, source))
    return rotor


def to_toml(rotor):
    """TOML text of ``rotor`` in the format of this module; ``loads(to_toml(rotor)) == rotor``."""
    doc = _document(rotor, "<python>")
    lines = ["# rotorgen rotor model, written by rotorgen.runtime.model.toml_io.to_toml (SI units)"]
    for name, kind in TABLES.items():
        if name not in doc:
            continue
        if name == "materials":
            for material, table in doc[name].items():
                lines += ["", f"[materials.{toml_key(material)}]", *toml_pairs(table)]
        elif kind == "table":
            lines += ["", f"[{name}]", *toml_pairs(doc[name])]
        else:
            for table in doc[name]:
                lines += ["", f"[[{name}]]", *toml_pairs(table)]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# Rotor -> document (for to_toml and validate)
# --------------------------------------------------------------------------------------------



def _document(rotor, source):
    """The TOML document (nested dicts) of ``rotor``: the inverse of ``Reader.rotor``."""
    if not isinstance(rotor, Rotor):
        raise ModelError(f"{source}: expected a rotorgen.runtime.model.rotor.Rotor, got {type(rotor).__name__}")
    doc = {"rotor": {"name": rotor.name, "description": rotor.description}}
    g_v, g_w = rotor.gravity
    doc["gravity"] = {"g_v": g_v, "g_w": g_w}
    materials, names = {}, {}
    for section in rotor.sections:
        m = section.material
        if m in names.values():
            continue
        name, i = m.name, 2
        while name in names:
            name, i = f"{m.name}_{i}", i + 1
        names[name] = m
        table = {"E": m.E, "rho": m.rho}
        table.update({k: v for k, v in (("G", m.G_shear), ("nu", m.nu)) if v is not None})
        materials[name] = table
    doc["materials"] = materials
    doc["shaft"] = [
        {
            "length": s.length, "outer_diameter": s.outer_diameter, "inner_diameter": s.inner_diameter,
            "material": next(n for n, m in names.items() if m is s.material or m == s.material),
            "elements": s.n_elements, "kappa": s.kappa, "shear": s.shear, "element": s.element,
            **({"element_parameters": dict(s.element_parameters)} if s.element_parameters else {}),
        }
        for s in rotor.sections
    ]
    doc["disc"] = [{"node": d.node, **named(d), "mass": d.mass, "J_d": d.J_d, "J_p": d.J_p} for d in rotor.discs]
    doc["unbalance"] = [{"node": u.node, "me": u.me, **typed_or_si(u.phase, DEGREE, "phase_deg", "phase_rad")} for u in rotor.unbalances]
    doc.update(_force_documents(rotor, source))
    damping = rotor.damping
    doc["damping"] = {"alpha": damping.alpha, "beta": damping.beta}
    if damping.modal_ratios:
        doc["damping"]["modal_ratios"] = list(damping.modal_ratios)
    if rotor.node_labels:
        doc["node_labels"] = {str(k): v for k, v in rotor.node_labels.items()}
    return {k: v for k, v in doc.items() if v != []}


def _force_documents(rotor, source):
    """{"bearing": [...], "seal": [...]}: the tables of the rotor's forces, each written by its kind."""
    doc = {name: [] for name in DEFAULT_TYPES}
    for place in ("bearings", "seals"):
        for force in getattr(rotor, place):
            if not isinstance(force, Force):
                raise ModelError(f"rotor.{place} of {source} holds a {type(force).__name__}; allowed: force kinds "
                                 "(subclasses of rotorgen.runtime.forces.base.Force: LinearBearing, BallBearing, Seal, ...)")
            tables_of_kind = doc[force.table]
            tables_of_kind.append(force.to_table(f"[[{force.table}]] #{len(tables_of_kind) + 1} of {source}"))
    return doc


