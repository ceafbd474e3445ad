"""The expression trees of the element text grammar (:mod:`rotorgen.runtime.model.element_text` parses into them).

``fold(algebra)`` evaluates a tree with the algebra's operations, from the left as Python does: :class:`Names`
collects the names a tree uses, :class:`Arithmetic` (subclassed by the readers) computes with Python's operators
on floats, NumPy arrays, CasADi or SymPy symbols.  ``const`` bounds an exact constant (None where the tree holds
a name): upper bounds of log10 of its numerator's and its denominator's magnitudes, for the parser's limit on
constants.
"""

import math


class Node:
    __slots__ = ("const",)
    tower = 0  # height of the power tower this node heads


class Number(Node):
    __slots__ = ("value",)

    def __init__(self, value):
        self.value = value  # Fraction: decimals are read exactly
        self.const = (_log10(value.numerator), _log10(value.denominator))

    def fold(self, algebra):
        return algebra.number(self.value)


class Name(Node):
    __slots__ = ("text",)

    def __init__(self, text):
        self.text, self.const = text, None

    def fold(self, algebra):
        return algebra.name(self.text)


class Constant(Node):
    __slots__ = ("text",)

    def __init__(self, text):
        self.text, self.const = text, (1.0, 0.0)

    def fold(self, algebra):
        return algebra.constant(self.text)


class Call(Node):
    __slots__ = ("function", "argument")

    def __init__(self, function, argument):
        self.function, self.argument = function, argument
        c = argument.const
        self.const = None if c is None else ((c[0] / 2, c[1] / 2) if function == "sqrt" else (0.0, 0.0))

    def fold(self, algebra):
        return algebra.call(self.function, self.argument.fold(algebra))


class Negative(Node):
    __slots__ = ("operand",)

    def __init__(self, operand):
        self.operand, self.const = operand, operand.const

    @property
    def tower(self):
        return self.operand.tower

    def fold(self, algebra):
        return algebra.negative(self.operand.fold(algebra))


class Sum(Node):
    """``first (op term)*`` with op ``+`` or ``-``."""

    __slots__ = ("first", "rest")

    def __init__(self, first, rest):
        self.first, self.rest = first, tuple(rest)
        terms = [first.const] + [t.const for _, t in self.rest]
        if any(c is None for c in terms):
            self.const = None
        else:  # a/b + c/d = (a d + c b)/(b d), for every term
            den = sum(d for _, d in terms)
            self.const = (math.log10(len(terms)) + max(n - d for n, d in terms) + den, den)

    def fold(self, algebra):
        value = self.first.fold(algebra)
        for op, term in self.rest:
            value = algebra.add(value, term.fold(algebra)) if op == "+" else algebra.sub(value, term.fold(algebra))
        return value


class Product(Node):
    """``first (op factor)*`` with op ``*`` or ``/``."""

    __slots__ = ("first", "rest")

    def __init__(self, first, rest):
        self.first, self.rest = first, tuple(rest)
        if first.const is None or any(f.const is None for _, f in self.rest):
            self.const = None
        else:
            n, d = first.const
            for op, f in self.rest:
                fn, fd = f.const if op == "*" else f.const[::-1]
                n, d = n + fn, d + fd
            self.const = (n, d)

    def fold(self, algebra):
        value = self.first.fold(algebra)
        for op, factor in self.rest:
            value = algebra.mul(value, factor.fold(algebra)) if op == "*" else algebra.div(value, factor.fold(algebra))
        return value


class Power(Node):
    __slots__ = ("base", "exponent", "tower")

    def __init__(self, base, exponent, exponent_value):
        self.base, self.exponent = base, exponent
        self.tower = 1 + exponent.tower
        if base.const is None or exponent_value is None:
            self.const = None
        else:
            n, d = base.const if exponent_value >= 0 else base.const[::-1]
            e = math.ceil(abs(exponent_value))
            self.const = (n * e, d * e)

    def fold(self, algebra):
        return algebra.power(self.base.fold(algebra), self.exponent.fold(algebra))


def _log10(n):
    return math.log10(abs(n)) if n else 0.0


class Names:
    """The algebra of the names a tree uses (a frozenset)."""

    empty = frozenset()

    def number(self, value):
        return self.empty

    def name(self, text):
        return frozenset((text,))

    def constant(self, text):
        return self.empty

    def call(self, function, argument):
        return argument

    def negative(self, operand):
        return operand

    def add(self, a, b):
        return a | b

    sub = mul = div = power = add


class Arithmetic:
    """The operations of an algebra by Python's operators (on floats, NumPy arrays, CasADi symbols, ...)."""

    def negative(self, operand):
        return -operand

    def add(self, a, b):
        return a + b

    def sub(self, a, b):
        return a - b

    def mul(self, a, b):
        return a * b

    def div(self, a, b):
        return a / b

    def power(self, a, b):
        return a**b


class Floats(Arithmetic):
    """Floating-point value of a tree without names (an exponent, for its limit)."""

    def number(self, value):
        return float(value)

    def constant(self, text):
        return math.pi

    def call(self, function, argument):
        return getattr(math, function)(argument)

    def power(self, a, b):
        value = a**b
        if isinstance(value, complex):
            raise ValueError("complex power")
        return value
