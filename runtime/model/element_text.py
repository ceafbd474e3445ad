"""The restricted text grammar of element matrices: tokens, limits, statements and expression trees.

One grammar serves two readers: the text files of ``rotorgen verify`` (:mod:`rotorgen.derive.textmatrix` turns
the trees into SymPy) and the element data files that ``rotorgen derive --out`` writes (:mod:`.element_data`
evaluates the trees on NumPy arrays and CasADi symbols).  Nothing here imports SymPy or evaluates text as
Python: a line is split into tokens by one regular expression and parsed by recursive descent into the trees
below, so ``M[1,1] = __import__('os')`` is a parse error.

Statements, one a line (``#`` starts a comment)::

    let mu = rho*A                 auxiliary name for later lines
    M[1,1] = mu*L/420*(156 + 294*Phi)     matrix entry, 1-based indices
    F[2] = mu*g_w*L/2              vector entry
    size M 8                       dimension of M (else the largest index)
    symmetric M  |  skew G         fill the other triangle
    element NAME                   header of an element data file: its name,
    parameters L rho ...           its parameters (known names from here on),
    time phi Omega Omega_dot       the time arguments of F (known names too),
    dofs v1 w1 ...                 its coordinates, in the order of rows and columns,
    matrices M G K ...             and its matrices

Expressions: integers, decimals and scientific numbers (kept exact), ``+ - * /``, powers ``^`` or ``**``
(right-associative, binding tighter than unary minus), parentheses, known names, ``sqrt``, ``sin``, ``cos``
and ``pi``; the precedence is Python's.

Limits (the ``MAX_*`` constants), checked while reading, before anything is evaluated, so that no input
can exhaust time, memory or the stack: the length and token count of the text and of a line, the length of
a number and the exponent of a decimal, the nesting depth, the height of a power tower, the value of an
exponent and the size of an exact constant.  Every error is a :class:`MatrixFileError` naming the source,
line, column, the token and what is allowed (for a limit: its name and value).
"""

import difflib
import math
import os
import re
import stat
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import NamedTuple

from rotorgen.runtime.model.element_trees import Call, Constant, Floats, Name, Negative, Number, Power, Product, Sum

MAX_TEXT_LENGTH = 2_000_000  # characters (bytes, for a file) of a whole text; a derived Timoshenko element: 6 kB
MAX_TEXT_TOKENS = 50_000  # tokens of a whole text; the Timoshenko element: 1,800
MAX_LINE_LENGTH = 100_000  # characters of one line
MAX_LINE_TOKENS = 25_000  # tokens of one line; the Timoshenko element: 22
MAX_NUMBER_LENGTH = 100  # characters of one number
MAX_DECIMAL_EXPONENT = 300  # |e| of a number written 1.5e-3
MAX_NESTING = 100  # depth of nested parentheses, signs, powers and calls
MAX_POWER_TOWER = 2  # powers whose exponent is a power: a^b^c, not a^b^c^d
MAX_EXPONENT = 16  # |value| of an exponent without names; elements have squares and cubes
MAX_CONSTANT_DIGITS = 300  # decimal digits of an exact constant's numerator or denominator (a float's range)
MAX_MATRIX_SIZE = 256  # rows of a matrix, entries of a vector

FUNCTIONS = ("sqrt", "sin", "cos")
CONSTANTS = ("pi",)
HEADER_KEYWORDS = ("element", "parameters", "time", "dofs", "matrices")
KEYWORDS = ("let", "size", "symmetric", "skew") + HEADER_KEYWORDS
DECLARING = ("parameters", "time")  # header lines whose names become known names

_TOKEN = re.compile(
    r"(?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)"
    r"|(?P<name>[A-Za-z_][A-Za-z_0-9]*)"
    r"|(?P<op>\*\*|[-+*/^()\[\],=])"
    r"|(?P<space>[ \t\r]+)"
    r"|(?P<comment>#.*)"
)
_DECIMAL_EXPONENT = re.compile(r"[eE]([+-]?)(\d+)$")


class MatrixFileError(ValueError):
    """A matrix text that does not follow the format; names source, line, column and token."""

    def __init__(self, message, source="<text>", line=None, column=None, token=None):
        super().__init__(f"{source}: {message}")
        self.source, self.line, self.column, self.token = source, line, column, token


def at_position(line, column):
    return f" at line {line}, column {column}"


def _limit(name):
    return f"the limit is {name} = {globals()[name]:,}"


class Token(NamedTuple):
    kind: str  # "number", "name", "op" or "end"
    text: str
    column: int  # 1-based


# ------------------------------------------------------------------------------------------------
# Statements
# ------------------------------------------------------------------------------------------------


@dataclass
class Statements:
    """The statements of a text, parsed and checked against the limits, nothing evaluated.

    Attributes
    ----------
    header : dict of str -> (tuple of str, int)
        Header lines (``element``, ``parameters``, ``time``, ``dofs``, ``matrices``): their names and line.
    lets : dict of str -> (Node, int)
        The ``let`` definitions in the order given, with their lines.
    entries : dict of str -> dict of tuple -> (Node, int)
        Entries by matrix or vector name: 1-based index ``(i, j)`` (matrix) or ``(i,)`` (vector) -> tree, line.
    sizes : dict of str -> (int, int)
        ``size`` lines: dimension and line.
    fills : dict of str -> (str, int)
        ``symmetric``/``skew`` lines: kind and line.
    source : str
        Where the text came from, for messages.
    """

    source: str
    header: dict = field(default_factory=dict)
    lets: dict = field(default_factory=dict)
    entries: dict = field(default_factory=dict)
    sizes: dict = field(default_factory=dict)
    fills: dict = field(default_factory=dict)


def _tokens(line, lineno, source, budget):
    """The tokens of one line; ``budget`` is the number of tokens the text may still have."""
    if len(line) > MAX_LINE_LENGTH:
        raise MatrixFileError(f"line {lineno} has {len(line):,} characters; {_limit('MAX_LINE_LENGTH')}", source, lineno, MAX_LINE_LENGTH + 1, "")
    out, pos, most = [], 0, min(MAX_LINE_TOKENS, budget)
    match = _TOKEN.match
    while pos < len(line):
        m = match(line, pos)
        if m is None:
            raise MatrixFileError(
                f"unexpected character {line[pos]!r}{at_position(lineno, pos + 1)}; expected a number, a name, "
                "an operator + - * / ^ **, parentheses, [i,j], = or a # comment",
                source, lineno, pos + 1, line[pos],
            )
        kind = m.lastgroup
        if kind != "space" and kind != "comment":
            if len(out) >= most:
                name = "MAX_LINE_TOKENS" if len(out) >= MAX_LINE_TOKENS else "MAX_TEXT_TOKENS"
                raise MatrixFileError(f"too many tokens{at_position(lineno, pos + 1)}; {_limit(name)}", source, lineno, pos + 1, m.group()[:20])
            if kind == "number":
                _check_number(m.group(), lineno, pos + 1, source)
            out.append(Token(kind, m.group(), pos + 1))
        pos = m.end()
    out.append(Token("end", "end of line", len(line) + 1))
    return out


def _check_number(text, lineno, column, source):
    """Refuse a number whose exact value would be costly to form (before ``Fraction`` forms it)."""
    if len(text) > MAX_NUMBER_LENGTH:
        raise MatrixFileError(
            f"the number{at_position(lineno, column)} has {len(text):,} characters; {_limit('MAX_NUMBER_LENGTH')}",
            source, lineno, column, text[:20] + "...",
        )
    exponent = _DECIMAL_EXPONENT.search(text)
    if exponent and int(exponent.group(2)) > MAX_DECIMAL_EXPONENT:
        raise MatrixFileError(
            f"the number {text!r}{at_position(lineno, column)} has the decimal exponent {exponent.group(1)}{int(exponent.group(2))}; "
            f"allowed is at most {MAX_DECIMAL_EXPONENT} in magnitude ({_limit('MAX_DECIMAL_EXPONENT')})",
            source, lineno, column, text,
        )


class _Line:
    """Recursive-descent parser over the tokens of one line."""

    def __init__(self, tokens, lineno, source, names):
        self.tokens, self.i, self.lineno, self.source, self.names = tokens, 0, lineno, source, names
        self.depth = 0

    @property
    def tok(self):
        return self.tokens[self.i]

    def fail(self, what, tok, detail=""):
        """The error ``what`` at ``tok``, then ``detail``."""
        return MatrixFileError(f"{what}{at_position(self.lineno, tok.column)}{detail}", self.source, self.lineno, tok.column, tok.text)

    def error(self, what, expected, tok=None):
        tok = tok or self.tok
        return MatrixFileError(
            f"{what} {tok.text!r}{at_position(self.lineno, tok.column)}; expected {expected}",
            self.source, self.lineno, tok.column, tok.text,
        )

    def take(self, kind=None, text=None, expected=None):
        tok = self.tok
        if (kind and tok.kind != kind) or (text and tok.text != text):
            raise self.error("unexpected", expected or repr(text or kind))
        self.i += 1
        return tok

    def at(self, *texts):
        return self.tokens[self.i].text in texts  # only an operator's text is an operator

    def integer(self, expected, limit=None):
        tok = self.take("number", expected=expected)
        if not tok.text.isdigit() or int(tok.text) < 1:
            raise self.error("not a positive integer:", expected, tok)
        if int(tok.text) > MAX_MATRIX_SIZE:
            raise self.fail(f"the index or size {int(tok.text):,}", tok, f" is larger than a matrix may be; {_limit('MAX_MATRIX_SIZE')}")
        return int(tok.text)

    def end(self):
        if self.tok.kind != "end":
            raise self.error("unexpected", "end of line (or an operator)")

    def checked(self, node, tok):
        """``node``, refused at ``tok`` when it is an exact constant beyond MAX_CONSTANT_DIGITS."""
        if node.const is not None and max(node.const) > MAX_CONSTANT_DIGITS:
            raise self.fail("the constant", tok, f" could have about {max(node.const):,.0f} digits; {_limit('MAX_CONSTANT_DIGITS')}")
        return node

    # expr := term (('+'|'-') term)* ; term := unary (('*'|'/') unary)*
    def expr(self):
        start = self.tok
        first, rest = self.term(), []
        while self.at("+", "-"):
            op = self.take().text
            rest.append((op, self.term()))
        return self.checked(Sum(first, rest), start) if rest else first

    def term(self):
        start = self.tok
        first, rest = self.unary(), []
        while self.at("*", "/"):
            op = self.take().text
            rest.append((op, self.unary()))
        return self.checked(Product(first, rest), start) if rest else first

    # unary := ('-'|'+') unary | power ; power := atom (('^'|'**') unary)?
    def unary(self):
        self.depth += 1
        if self.depth > MAX_NESTING:
            raise self.fail("nesting", self.tok, f" is deeper than {MAX_NESTING} levels of parentheses, signs, powers and calls; {_limit('MAX_NESTING')}")
        try:
            if self.at("-"):
                self.take()
                return Negative(self.unary())
            if self.at("+"):
                self.take()
                return self.unary()
            base = self.atom()
            if not self.at("^", "**"):
                return base
            op = self.take()
            exponent = self.unary()
            return self.checked(Power(base, exponent, self.exponent_value(exponent, op)), op)
        finally:
            self.depth -= 1

    def exponent_value(self, exponent, op):
        """The value of an exponent without names (None with names), refused beyond the limits."""
        if exponent.tower + 1 > MAX_POWER_TOWER:
            raise self.fail(f"a tower of {exponent.tower + 1} powers", op, f"; {_limit('MAX_POWER_TOWER')} (write the exponent out)")
        if exponent.const is None:
            return None
        try:
            value = exponent.fold(Floats())
        except (ArithmeticError, ValueError):
            value = math.nan
        if not abs(value) <= MAX_EXPONENT:
            raise self.fail(f"the exponent after {op.text!r}", op, f" is {value:g}; allowed is at most {MAX_EXPONENT} in magnitude ({_limit('MAX_EXPONENT')})")
        return value

    def atom(self):
        tok = self.tok
        expected = "a number, a symbol, a function call or '('"
        if tok.kind == "number":
            self.take()
            return self.checked(Number(Fraction(tok.text)), tok)
        if self.at("("):
            self.take()
            value = self.expr()
            self.take("op", ")", expected="')'")
            return value
        if tok.kind == "name":
            self.take()
            if tok.text in FUNCTIONS:
                self.take("op", "(", expected=f"'(' after the function {tok.text}")
                arg = self.expr()
                self.take("op", ")", expected="')'")
                return Call(tok.text, arg)
            if tok.text in CONSTANTS:
                return Constant(tok.text)
            if tok.text in self.names:
                return Name(tok.text)
            known = sorted(self.names) + sorted(FUNCTIONS) + sorted(CONSTANTS)
            close = difflib.get_close_matches(tok.text, known, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise MatrixFileError(
                f"unknown symbol {tok.text!r}{at_position(self.lineno, tok.column)}; known: {', '.join(known)}{hint}",
                self.source, self.lineno, tok.column, tok.text,
            )
        raise self.error("unexpected", expected)

    def new_name(self, expected):
        name = self.take("name", expected=expected)
        if name.text in self.names or name.text in FUNCTIONS or name.text in CONSTANTS or name.text in KEYWORDS:
            raise self.error("name already defined:", "a new name", name)
        return name


def parse_statements(text, symbols=(), source="<text>"):
    """The :class:`Statements` of ``text``.

    Parameters
    ----------
    text : str
    symbols : iterable of str, optional
        the names known from the start; default none.
    source : str, optional
        names the text in messages; default "<text>".

    Returns
    -------
    Statements

    Raises
    ------
    MatrixFileError
        naming source, line and column, where the text is longer than MAX_TEXT_LENGTH or does not follow the grammar.
    """
    if len(text) > MAX_TEXT_LENGTH:
        line = text.count("\n", 0, MAX_TEXT_LENGTH) + 1
        column = MAX_TEXT_LENGTH - text.rfind("\n", 0, MAX_TEXT_LENGTH)
        raise MatrixFileError(f"the text has {len(text):,} characters; {_limit('MAX_TEXT_LENGTH')} (passed{at_position(line, column)})", source, line, column, "")
    given = frozenset(symbols)
    names = set(given)
    out = Statements(source)
    budget = MAX_TEXT_TOKENS
    for lineno, raw in enumerate(text.split("\n"), start=1):
        toks = _tokens(raw, lineno, source, budget)
        budget -= len(toks) - 1
        if toks[0].kind != "end":
            _statement(_Line(toks, lineno, source, names), out, names, given)
    return out


def _statement(p, out, names, given):
    """Parse one statement into ``out``; ``names`` are the names known so far, ``given`` the caller's (which a
    ``parameters`` or ``time`` line may declare again)."""
    lineno = p.lineno
    head = p.take("name", expected="let, size, symmetric, skew, a header keyword or an entry NAME[i,j]")
    if head.text == "let":
        name = p.new_name("the name being defined")
        p.take("op", "=", expected="'='")
        value = p.expr()
        p.end()
        names.add(name.text)
        out.lets[name.text] = (value, lineno)
    elif head.text == "size":
        name = p.take("name", expected="a matrix name")
        n = p.integer("the dimension, a positive integer")
        p.end()
        out.sizes[name.text] = (n, lineno)
    elif head.text in ("symmetric", "skew"):
        name = p.take("name", expected="a matrix name")
        p.end()
        if name.text in out.fills and out.fills[name.text][0] != head.text:
            raise p.error(f"{name.text} was declared {out.fills[name.text][0]} on line {out.fills[name.text][1]}, now", "one of symmetric or skew", head)
        out.fills[name.text] = (head.text, lineno)
    elif head.text in HEADER_KEYWORDS:
        if head.text in out.header:
            raise p.fail(f"a second '{head.text}' line", head, f"; the first is line {out.header[head.text][1]}")
        listed = []
        while p.tok.kind != "end":
            declares = head.text in DECLARING and p.tok.text not in given
            tok = p.new_name(f"a name for {head.text}") if declares else p.take("name", expected=f"a name for {head.text}")
            if tok.text in listed:
                raise p.error("repeated name", f"distinct names for {head.text}", tok)
            listed.append(tok.text)
        if not listed or (head.text == "element" and len(listed) > 1):
            raise p.error("unexpected", "one name" if head.text == "element" else "one or more names")
        if head.text in DECLARING:
            names.update(listed)
        out.header[head.text] = (tuple(listed), lineno)
    else:
        _entry(p, head, out)


def _entry(p, head, out):
    p.take("op", "[", expected=f"'[' after the matrix name {head.text} (or a keyword: {', '.join(KEYWORDS)})")
    index = [p.integer("a 1-based row index")]
    if p.at(","):
        p.take()
        index.append(p.integer("a 1-based column index"))
    p.take("op", "]", expected="',' or ']'")
    p.take("op", "=", expected="'='")
    value = p.expr()
    p.end()
    given = out.entries.setdefault(head.text, {})
    if given and len(next(iter(given))) != len(index):
        raise p.fail(f"the entry of {head.text}", head, f": {head.text} has {'matrix entries [i,j]' if len(index) == 1 else 'vector entries [i]'} above; give entries of one kind")
    key = tuple(index)
    if key in given:
        where = ",".join(map(str, key))
        raise p.fail(f"{head.text}[{where}] given twice (lines {given[key][1]} and {p.lineno})", head)
    given[key] = (value, p.lineno)


# ------------------------------------------------------------------------------------------------
# Files
# ------------------------------------------------------------------------------------------------


def read_text_file(path):
    """The text of the UTF-8 file ``path`` (a BOM is dropped).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    str

    Raises
    ------
    MatrixFileError
        naming the file, without blocking and before reading more than MAX_TEXT_LENGTH bytes: a missing file, a
        FIFO, device or folder, a larger file, bytes that are not UTF-8.
    """
    limit = MAX_TEXT_LENGTH
    source = str(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise MatrixFileError("no such file", source) from None
    except OSError as exc:
        raise MatrixFileError(f"cannot read it: {exc.strerror}", source) from None
    if not stat.S_ISREG(info.st_mode):
        kind = "folder" if stat.S_ISDIR(info.st_mode) else "FIFO" if stat.S_ISFIFO(info.st_mode) else "device or socket"
        raise MatrixFileError(f"is a {kind}, not a regular file; give a text file", source)
    if info.st_size > limit:
        raise MatrixFileError(f"has {info.st_size:,} bytes; {_limit('MAX_TEXT_LENGTH')}", source)
    try:
        with open(Path(path), "rb") as fh:
            data = fh.read(limit + 1)
    except OSError as exc:
        raise MatrixFileError(f"cannot read it: {exc.strerror}", source) from None
    if len(data) > limit:
        raise MatrixFileError(f"has more than {limit:,} bytes; {_limit('MAX_TEXT_LENGTH')}", source)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise MatrixFileError(
            f"is not a UTF-8 text file: byte 0x{data[exc.start]:02x} at line {line} (offset {exc.start}) cannot be decoded",
            source, line,
        ) from None
