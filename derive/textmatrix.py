"""A restricted reader for matrices typed as text, e.g. from a publication.

Nothing in a file is evaluated as Python: :mod:`rotorgen.runtime.model.element_text` (the grammar the
runtime's element data files share, with its limits on size, nesting and exponents) splits the
text into tokens and parses it into trees, and the SymPy expression is built from those directly
(``sp.Integer``, ``sp.Rational``, ``sp.Add``, ``sp.Mul``, ``sp.Pow``), so a line such as
``M[1,1] = __import__('os')`` is a parse error.

Format, one statement per line::

    # Nelson (1980), translational mass, V-Γ plane     <- comment (also after a statement)
    size M 8                       # optional: the dimension of M (else the largest index)
    let mu = rho*A                 # auxiliary definition, usable on later lines
    M[1,1] = mu*L/420*(156 + 294*Phi + 140*Phi^2)
    M[1,4] = 22*L*mu*L/420         # 1-based indices, as in publications; missing entries are 0
    symmetric M                    # fill the lower triangle from the upper (or vice versa)
    skew G                         # G[j,i] = -G[i,j]; a given diagonal entry must be 0

Expressions: integers, decimals and scientific numbers (read exactly, ``38.5`` is 77/2),
``+ - * /``, powers ``^`` or ``**`` (right-associative, binding tighter than unary minus:
``-x^2 = -(x^2)``, and ``2^-1`` is allowed), parentheses, the caller's symbols, ``let`` names,
the functions ``sqrt``, ``sin``, ``cos`` and the constant ``pi``.  Vectors have entries
``F[i]``; the header lines of an element data file (``element``, ``parameters``, ...) are read too.

A ``symmetric``/``skew`` directive is an error if an entry and its mirror are both given and
disagree.  Every error is a :class:`MatrixFileError` naming the file, line, column, the
offending token and what was expected.
"""

from dataclasses import dataclass, field

import sympy as sp

from rotorgen.runtime.model.element_text import MatrixFileError, at_position, parse_statements, read_text_file

__all__ = ["MatrixFileError", "MatrixText", "load_matrix_text", "parse_matrix_text"]

FUNCTIONS = {"sqrt": sp.sqrt, "sin": sp.sin, "cos": sp.cos}
CONSTANTS = {"pi": sp.pi}


@dataclass(frozen=True)
class MatrixText:
    """The content of a matrix text file.

    Attributes
    ----------
    matrices : dict of str -> sympy.Matrix, each shape (n, n)
        The matrices named in the file (``M``, ``G``, ``K``, ...), zeros where no entry is given.
    lets : dict of str -> sympy expression
        The ``let`` definitions, in terms of the caller's symbols.
    source : str
        Where the text came from (a path or ``"<text>"``), for messages.
    vectors : dict of str -> sympy.Matrix, each shape (n, 1)
        The vectors (entries ``F[i]``), zeros where no entry is given.
    """

    matrices: dict
    lets: dict
    source: str
    vectors: dict = field(default_factory=dict)


class _SymPy:
    """The algebra that builds a tree as SymPy expressions: exact numbers, names from ``names``."""

    def __init__(self, names):
        self.names = names

    def number(self, value):
        return sp.Integer(value.numerator) if value.denominator == 1 else sp.Rational(value.numerator, value.denominator)

    def name(self, text):
        return self.names[text]

    def constant(self, text):
        return CONSTANTS[text]

    def call(self, function, argument):
        return FUNCTIONS[function](argument)

    def negative(self, operand):
        return sp.Mul(-1, operand)

    def add(self, a, b):
        return sp.Add(a, b)

    def sub(self, a, b):
        return sp.Add(a, sp.Mul(-1, b))

    def mul(self, a, b):
        return sp.Mul(a, b)

    def div(self, a, b):
        return sp.Mul(a, sp.Pow(b, -1))

    def power(self, a, b):
        return sp.Pow(a, b)


def parse_matrix_text(text, symbols, source="<text>"):
    """Read matrices from ``text`` over ``symbols`` (dict name -> sympy Symbol); a :class:`MatrixText`.

    Names that a ``parameters`` or ``time`` header line declares and ``symbols`` lacks become plain symbols."""
    statements = parse_statements(text, symbols, source)
    names = dict(symbols)
    for keyword in ("parameters", "time"):
        for name in statements.header.get(keyword, ((), 0))[0]:
            names.setdefault(name, sp.Symbol(name))
    algebra = _SymPy(names)
    lets = {}
    for name, (tree, _) in statements.lets.items():
        names[name] = lets[name] = tree.fold(algebra)
    entries = {
        name: {index: (tree.fold(algebra), lineno) for index, (tree, lineno) in given.items()}
        for name, given in statements.entries.items()
    }
    vectors = {name: _vector(name, given, statements.sizes.get(name), source) for name, given in entries.items() if len(next(iter(given))) == 1}
    matrices = {}
    for name in [n for n in entries if n not in vectors] + [n for n in list(statements.sizes) + list(statements.fills) if n not in entries]:
        if name in matrices:
            continue
        matrices[name] = _assemble(name, entries.get(name, {}), statements.sizes.get(name), statements.fills.get(name), source)
    return MatrixText(matrices, lets, source, vectors)


def _vector(name, given, size, source):
    n = max(i for (i,) in given) if size is None else size[0]
    if n < max(i for (i,) in given):
        (i,), (_, at) = max(given.items())
        raise MatrixFileError(f"{name}[{i}] outside the stated size {n} (line {size[1]}){at_position(at, 1)}", source, at, 1, f"{name}[{i}]")
    vec = sp.zeros(n, 1)
    for (i,), (value, _) in given.items():
        vec[i - 1, 0] = value
    return vec


def _assemble(name, given, size, fill, source):
    n_used = max((max(ij) for ij in given), default=0)
    if size is not None:
        n, lineno = size
        if n_used > n:
            (i, j), (_, at) = max(given.items(), key=lambda kv: max(kv[0]))
            raise MatrixFileError(f"{name}[{i},{j}] outside the stated size {n} (line {lineno}){at_position(at, 1)}", source, at, 1, f"{name}[{i},{j}]")
    else:
        n = n_used
    mat = sp.zeros(n, n)
    for (i, j), (value, _) in given.items():
        mat[i - 1, j - 1] = value
    if fill is None:
        return mat
    kind, fill_line = fill
    sign = 1 if kind == "symmetric" else -1
    for (i, j), (value, lineno) in given.items():
        if i == j:
            if kind == "skew" and sp.cancel(value) != 0:
                raise MatrixFileError(f"{name}[{i},{i}] = {value} is not 0 in the skew matrix {name}{at_position(lineno, 1)}", source, lineno, 1, f"{name}[{i},{i}]")
            continue
        if (j, i) in given:
            other, other_line = given[(j, i)]
            if sp.cancel(other - sign * value) != 0:
                raise MatrixFileError(
                    f"{name}[{j},{i}] (line {other_line}) disagrees with {name}[{i},{j}] (line {lineno}) in the {kind} matrix {name} "
                    f"(declared on line {fill_line}): expected {sign * value}, given {other}{at_position(other_line, 1)}",
                    source, other_line, 1, f"{name}[{j},{i}]",
                )
        else:
            mat[j - 1, i - 1] = sign * value
    return mat


def load_matrix_text(path, symbols):
    """Read the matrix text file at ``path`` (refused unless a regular UTF-8 file within the text limits);
    see :func:`parse_matrix_text`."""
    return parse_matrix_text(read_text_file(path), symbols, source=str(path))
