"""Exact arithmetic of element-matrix entries: polynomials over Q in an element's symbols and in the inverses of
the bases of its negative powers (:class:`Algebra`), and the canonical and factored forms of an entry that the
generated code prints (:func:`canonical`, :func:`factor_collected`).  Used by :mod:`.lagrange`.
"""

import functools

import sympy as sp


class Algebra:
    """Polynomials over Q in an element's symbols and in the inverses of the bases of its negative powers.

    The entries of element matrices are long sums of products of fractions (1/L, 1/(Φ + 1)², ...); SymPy's
    ``expand`` and ``cancel`` on expression trees take most of a derivation's time for them.  Here each inverse
    b⁻¹ is a generator of a sparse polynomial ring, so that sums, products and derivatives are polynomial
    arithmetic; :meth:`expr` turns an element back into one cancelled fraction, the value of
    ``cancel(expand(...))``.  ``ok`` is False where an expression is outside the ring (a function such as
    sin(φ + β), a fractional power, a float): the caller then works on expressions.
    """

    def __init__(self, exprs, symbols=()):
        from sympy.polys.rings import ring

        exprs = [sp.sympify(e) for e in exprs]
        powers = set().union(*(e.atoms(sp.Pow) for e in exprs)) if exprs else set()
        self.ok = all(p.exp.is_Integer for p in powers) and not any(e.atoms(sp.Function) or e.has(sp.Float) for e in exprs)
        self.bases = sorted({p.base for p in powers if p.exp.is_Integer and p.exp < 0}, key=sp.default_sort_key)
        self.names = [sp.Dummy(f"inv{i}") for i in range(len(self.bases))]
        gens = set(symbols).union(*(e.atoms(sp.Symbol) for e in exprs)) if exprs else set(symbols)
        self.gens = sorted(gens, key=sp.default_sort_key) or [sp.Dummy()]
        self.ok = self.ok and not any(b.has(*self.names) for b in self.bases)
        if self.ok:
            self.ring = ring([*self.gens, *self.names], sp.QQ)[0]
            self.plain = ring(self.gens, sp.QQ)[0]
            self.base_polys = [self.plain.from_expr(b) for b in self.bases]

    def element(self, expr):
        """``expr`` as a ring element."""
        inverse = {p: self.names[self.bases.index(p.base)] ** (-p.exp) for p in sp.sympify(expr).atoms(sp.Pow)
                   if p.exp < 0}
        return self.ring.from_expr(sp.sympify(expr).xreplace(inverse))

    def gen(self, symbol):
        return self.ring.gens[self.gens.index(symbol)] if symbol in self.gens else None

    def fraction(self, P):
        """(numerator, powers) of the ring element ``P``: the numerator in the plain ring (no inverses) and the
        power of each base in the denominator, the highest power of its inverse in ``P`` (uncancelled)."""
        n = len(self.gens)
        top = [max((m[n + i] for m in P.monoms()), default=0) for i in range(len(self.bases))]
        numerator, powers = self.plain.zero, {}
        for monom, coeff in P.terms():
            term = self.plain({tuple(monom[:n]): coeff})
            for i, (b, k, j) in enumerate(zip(self.base_polys, top, monom[n:])):
                if k - j not in powers.setdefault(i, {}):
                    powers[i][k - j] = b ** (k - j)
                term *= powers[i][k - j]
            numerator += term
        return numerator, top

    def expr(self, P):
        """The ring element ``P`` as one cancelled fraction (numerator / denominator, expanded)."""
        numerator, top = self.fraction(P)
        denominator = self.plain.one
        for b, k in zip(self.base_polys, top):
            denominator *= b**k
        numerator, denominator = numerator.cancel(denominator)
        return numerator.as_expr() / denominator.as_expr()

    def factored(self, P):
        """The ring element ``P`` as a product of its numerator's factors over Q over those of its denominator,
        common ones cancelled (a form of ``factor``, in a ring of the symbols ``P`` holds, without SymPy's
        expression trees).  A rational multiple of an element factored before is not factored again: it has the
        same factors, its content multiplied."""
        content, d, above, below = self._factored_parts(P.monic())
        return sp.Rational(P.LC * content) / d * above / below

    @functools.lru_cache(maxsize=None)
    def _factored_parts(self, P):
        """(content c, numeric denominator d, numerator's factors, denominator's factors) of the ring element ``P``:
        :meth:`factored` is ``c / d * above / below``."""
        from sympy.polys.rings import ring

        numerator, top = self.fraction(P)
        used = sorted({i for m in numerator.monoms() for i, k in enumerate(m) if k})
        small = ring([self.gens[i] for i in used] or [sp.Dummy()], sp.QQ)[0]
        c, factors = small({tuple(m[i] for i in used) or (0,): v for m, v in numerator.terms()}).factor_list()
        above = {f.as_expr(): k for f, k in factors}
        below = {}
        for i, k in enumerate(top):
            for f, j in self._base_factors(i):
                below[f] = below.get(f, 0) + j * k
        d = sp.Integer(1)
        for f in list(below):
            if f.is_Number:
                d *= f ** below.pop(f)
                continue
            common = min(below[f], above.get(f, 0))
            if common:
                above[f] -= common
                below[f] -= common
        return c, d, sp.Mul(*(f**k for f, k in above.items())), sp.Mul(*(f**k for f, k in below.items()))

    @functools.lru_cache(maxsize=None)
    def _base_factors(self, i):
        """[(factor expression, multiplicity)] of base i over Q, its numeric content first."""
        c, factors = sp.factor_list(self.bases[i])
        return [(sp.Integer(c) if c.is_Integer else sp.Rational(c), 1)] + [(f, k) for f, k in factors]

    def collected(self, P, symbols):
        """[(monomial in ``symbols``, ring element)]: ``P`` as the sum of the monomials times their coefficients."""
        where = [self.gens.index(x) for x in symbols]
        groups = {}
        for monom, coeff in P.terms():
            key = tuple(monom[i] for i in where)
            rest = list(monom)
            for i in where:
                rest[i] = 0
            groups.setdefault(key, []).append((tuple(rest), coeff))
        return [(sp.Mul(*(x**k for x, k in zip(symbols, key))), self.ring(dict(terms))) for key, terms in sorted(groups.items())]


def canonical(expr):
    """``expr`` as one fraction of expanded polynomials, the value of ``cancel(expand(expr))`` (through
    :class:`Algebra`, or SymPy's expressions where it cannot hold ``expr``)."""
    algebra = Algebra([expr])
    return algebra.expr(algebra.element(expr)) if algebra.ok else sp.cancel(sp.expand(expr))


def factor_collected(expr, collect=()):
    """``expr`` factored; with ``collect``, the sum of the monomials in those symbols times their factored
    coefficients."""
    if not collect or expr == 0:
        return sp.factor(expr)
    numerator, denominator = sp.fraction(expr)
    terms = sp.Poly(numerator, *collect).terms()
    return sp.Add(*(sp.Mul(*(x**k for x, k in zip(collect, monom))) * sp.factor(coeff / denominator) for monom, coeff in terms))
