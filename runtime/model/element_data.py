"""Element data files: an element's matrices and force as text, evaluated without running any code.

``rotorgen derive --energies FILE --out DIR`` writes each element as ``DIR/<name>.element`` beside its Python
module, and model files name it (``element = "my_shaft.element"``).  The file is in the grammar of
:mod:`.element_text`: a header, then ``let`` lines (the common subexpressions, each output's prefixed by its
name) and the nonzero entries of every matrix and of the force vector F::

    element timoshenko_shaft
    parameters L rho A I_d I_p E Phi g_v g_w
    time phi Omega Omega_dot
    dofs v1 w1 theta_y1 theta_z1 v2 w2 theta_y2 theta_z2
    matrices M G K K_Omega_dot
    let M_x0 = 252*I_d
    M[1,1] = M_x7
    F[1] = (1/2)*A*L*g_v*rho

:func:`read_element` parses the file into expression trees and returns an :class:`ElementData` with the
interface of a generated module (``NAME``, ``PARAMETERS``, ``TIME``, ``DOFS``, ``MATRICES``, a function per
matrix and ``F``), whose functions evaluate the trees through :mod:`rotorgen.generated._backend` exactly as
the generated code does: on floats or NumPy arrays (broadcast over many elements), CasADi SX/MX or SymPy
symbols.  No ``exec``, ``eval`` or import of the file's text, and no SymPy.
"""

from dataclasses import dataclass

from rotorgen.generated._backend import backend

from rotorgen.runtime.model.element_text import MatrixFileError, parse_statements, read_text_file
from rotorgen.runtime.model.element_trees import Arithmetic, Names

DATA_SUFFIX = ".element"
MATRIX_NAMES = ("M", "C", "G", "K", "K_Omega_dot", "K_Omega2")  # the coefficients of the equation of motion
TIME = ("phi", "Omega", "Omega_dot")  # F's time arguments, in this order
FORCE = "F"


@dataclass(frozen=True)
class _Output:
    """One function of the element: its arguments, the lets it needs (in order) and its nonzero entries (0-based)."""

    name: str
    arguments: tuple
    shape: tuple
    lets: tuple
    entries: tuple


class _Evaluation(Arithmetic):
    """The algebra of evaluation: names from ``values``, functions and rationals from the backend ``b``.

    A quotient of two integers is ``b.rational(p, q)``, as the generated code writes it: a float on NumPy and
    CasADi, an exact Rational on SymPy.
    """

    def __init__(self, values, b):
        self.values, self.b = values, b

    def number(self, value):
        return value.numerator if value.denominator == 1 else self.b.rational(value.numerator, value.denominator)

    def name(self, text):
        return self.values[text]

    def constant(self, text):
        return self.b.pi

    def call(self, function, argument):
        return getattr(self.b, function)(argument)

    def div(self, a, b):
        if type(a) is int and type(b) is int:
            return self.b.rational(a, b)
        return a / b


class ElementData:
    """An element read from its data file, with the interface of a generated element module.

    Attributes
    ----------
    NAME : str
        The element's name.
    PARAMETERS : tuple of str
        The arguments of every matrix function, in order (SI units).
    TIME : tuple of str
        F's further arguments: the spin angle phi (rad), the speed Omega (rad/s), Omega_dot (rad/s²).
    DOFS : tuple of str
        The coordinates, the order of rows and columns.
    MATRICES : tuple of str
        The matrices it has, each a function of PARAMETERS returning shape (..., n, n); ``F`` returns (..., n).
    source : str
        The file it was read from.
    """

    def __init__(self, name, parameters, dofs, matrices, outputs, source):
        self.NAME, self.PARAMETERS, self.TIME, self.DOFS, self.MATRICES = name, parameters, TIME, dofs, matrices
        self.source = source
        self._outputs = {o.name: o for o in outputs}

    def __getattr__(self, name):
        outputs = self.__dict__.get("_outputs", {})
        if name not in outputs:
            raise AttributeError(f"element {self.__dict__.get('NAME')!r} has no function {name!r}")
        return lambda *args: self.evaluate(name, args)

    def evaluate(self, name, args):
        """The matrix (or F) ``name`` at the arguments ``args``.

        Parameters
        ----------
        name : str
            a matrix of MATRICES, or "F".
        args : sequence
            its arguments in order (PARAMETERS, for F then TIME), floats, NumPy arrays, CasADi or SymPy symbols.

        Returns
        -------
        matrix or vector of the arguments' backend
            shape (..., n, n), or (..., n) for F.

        Raises
        ------
        TypeError
            where the number of arguments is wrong.
        """
        out = self._outputs[name]
        if len(args) != len(out.arguments):
            raise TypeError(f"{self.NAME}.{name}() takes {len(out.arguments)} arguments ({', '.join(out.arguments)}), {len(args)} given")
        b = backend(*args)
        values = dict(zip(out.arguments, args))
        algebra = _Evaluation(values, b)
        for let, tree in out.lets:
            values[let] = tree.fold(algebra)
        entries = tuple((*index, tree.fold(algebra)) for index, tree in out.entries)
        return b.matrix(*out.shape, entries) if len(out.shape) == 2 else b.vector(*out.shape, entries)

    def __repr__(self):
        return f"<element {self.NAME!r} from {self.source}>"


def read_element(path):
    """The :class:`ElementData` of the data file ``path``.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    ElementData

    Raises
    ------
    MatrixFileError
        naming file and line.
    """
    return parse_element(read_text_file(path), str(path))


def parse_element(text, source="<text>"):
    """The :class:`ElementData` of the text of an element data file (see the module docstring).

    Parameters
    ----------
    text : str
    source : str, optional
        names the text in messages; default "<text>".

    Returns
    -------
    ElementData

    Raises
    ------
    MatrixFileError
        naming source and line, where the text does not follow the format.
    """
    statements = parse_statements(text, source=source)
    header = _header(statements)
    name, parameters, dofs, matrices = (header[k] for k in ("element", "parameters", "dofs", "matrices"))
    n = len(dofs)
    for fill, (kind, line) in statements.fills.items():
        raise MatrixFileError(f"'{kind} {fill}' on line {line}: an element data file gives every entry", source, line)
    for output, (size, line) in statements.sizes.items():
        if size != n:
            raise MatrixFileError(f"size {output} {size} on line {line}: the element has {n} dofs", source, line)
    names = Names()
    lets = [(let, tree, tree.fold(names), line) for let, (tree, line) in statements.lets.items()]
    outputs = []
    for output, given in statements.entries.items():
        if output not in matrices and output != FORCE:
            line = next(iter(given.values()))[1]
            raise MatrixFileError(f"entries of {output} on line {line}: not among the matrices ({', '.join(matrices)}) nor {FORCE}", source, line)
    for output in matrices + (FORCE,):
        given = statements.entries.get(output, {})
        shape = (n,) if output == FORCE else (n, n)
        arguments = parameters + TIME if output == FORCE else parameters
        entries = []
        for index, (tree, line) in given.items():
            if len(index) != len(shape) or max(index) > n:
                form = f"{output}[i]" if output == FORCE else f"{output}[i,j]"
                raise MatrixFileError(f"{output}[{','.join(map(str, index))}] on line {line}: entries are {form} with 1 <= i, j <= {n}", source, line)
            entries.append((tuple(i - 1 for i in index), tree, line))
        needed = _needed(lets, [(tree.fold(names), line) for _, tree, line in entries], arguments, output, source)
        outputs.append(_Output(output, arguments, shape, needed, tuple((index, tree) for index, tree, _ in entries)))
    return ElementData(name[0], parameters, dofs, matrices, outputs, source)


def _header(statements):
    source = statements.source
    missing = [k for k in ("element", "parameters", "time", "dofs", "matrices") if k not in statements.header]
    if missing:
        raise MatrixFileError(
            f"no '{missing[0]}' line; an element data file starts with the lines element, parameters, time, dofs "
            "and matrices (as `rotorgen derive --out` writes it)", source)
    header = {k: v for k, (v, _) in statements.header.items()}
    time, line = statements.header["time"]
    if time != TIME:
        raise MatrixFileError(f"time {' '.join(time)} on line {line}: allowed is 'time {' '.join(TIME)}'", source, line)
    matrices, line = statements.header["matrices"]
    unknown = [m for m in matrices if m not in MATRIX_NAMES]
    if unknown or not {"M", "K"} <= set(matrices):
        raise MatrixFileError(
            f"matrices {' '.join(matrices)} on line {line}: allowed are {', '.join(MATRIX_NAMES)}, with M and K among them", source, line)
    return header


def _needed(lets, uses, arguments, output, source):
    """The lets an output needs, in the file's order, given the names its entries ``uses`` (with lines); refused
    where it needs a name that is not among its arguments (a matrix that would depend on the time arguments)."""
    wanted = set().union(*(u for u, _ in uses)) if uses else set()
    line_of = {}
    for u, line in uses:
        for name in u:
            line_of.setdefault(name, line)
    needed = []
    for let, tree, used, line in reversed(lets):
        if let in wanted:
            needed.append((let, tree))
            wanted |= used
            for name in used:
                line_of.setdefault(name, line)
    let_names = {let for let, *_ in lets}
    foreign = sorted(wanted - set(arguments) - let_names)
    if foreign:
        line = line_of[foreign[0]]
        raise MatrixFileError(
            f"{output} depends on {', '.join(foreign)} (line {line}); its arguments are {', '.join(arguments)}", source, line)
    return tuple(reversed(needed))
