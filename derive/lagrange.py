"""The general step: energies and an interpolation -> element matrices, by Lagrange's equations.

Given a kinetic energy T, a strain energy U and the work W of applied forces (densities per
unit length over 0 <= s <= L, or totals for a rigid body), and fields interpolated as
``f = N(s) q(t)``, the element Lagrangian ``L(q, q̇, t) = ∫ (T − U + W) ds`` is a quadratic
form in ``x = (q, q̇)`` whose coefficients may depend on the spin angle φ(t) and speed
Ω(t) = φ'(t).  Writing ``L = ½ xᵀ H x + gᵀ x + c``, Lagrange's equations
``d/dt ∂L/∂q̇ − ∂L/∂q = 0`` give exactly

    M q̈ + (C + Ω G) q̇ + (K + Ω̇ K_Omega_dot + Ω² K_Omega2) q = F(φ, Ω, Ω̇),

    M = H_q̇q̇,   C + Ω G = H_q̇q − H_qq̇ + d/dt H_q̇q̇,   K + … = d/dt H_q̇q − H_qq,
    F = g_q − d/dt g_q̇,

with d/dt acting on coefficients through φ̇ = Ω and Ω̇.  This is the whole derivation: it
serves any quadratic energies a user writes, not only the paper's.
"""

import functools
from dataclasses import dataclass, field

import sympy as sp

from .algebra import Algebra, canonical, factor_collected
from .errors import DerivationError
from .shape import Interpolation, field_jet
from .symbols import Omega_dot_s, Omega_s, phi_s, s, t, time_symbols


@dataclass(frozen=True)
class EnergyModel:
    """The energies of one element and how its fields are interpolated.

    Attributes
    ----------
    name : str
        Identifier, used as the name of the generated module.
    title : str
        One line saying what the model is and which equations it implements.
    kinetic, strain, work : sympy expressions
        Kinetic energy T, strain energy U and work W of applied forces: densities per unit
        length when the interpolation has a length, totals for a rigid body.  W may not
        depend on velocities.
    interpolation : Interpolation
        Fields in terms of nodal coordinates.
    parameters : tuple of sympy symbols
        The element's parameters in the order of the generated functions' arguments.
    substitutions : dict
        Applied to every matrix entry after integration (e.g. κGA -> 12 E I_d/(Φ L²)).
    collect : tuple of sympy symbols
        Symbols in which every entry is a polynomial (e.g. the tapered element's section coefficients): each entry
        is written as the sum of their monomials times a factored coefficient, instead of factored whole, which
        for many such symbols is slow and finds few common factors.
    """

    name: str
    title: str
    kinetic: sp.Expr
    strain: sp.Expr
    work: sp.Expr
    interpolation: Interpolation
    parameters: tuple
    substitutions: dict = field(default_factory=dict)
    collect: tuple = ()


@dataclass(frozen=True)
class ElementMatrices:
    """Element matrices of ``M q̈ + (C + Ω G) q̇ + (K + Ω̇ K_Omega_dot + Ω² K_Omega2) q = F``.

    Attributes
    ----------
    model : EnergyModel
        The energies they were derived from.
    dofs : tuple of str
        Names of the element coordinates, the order of rows and columns.
    matrices : dict of str -> sympy.Matrix, each shape (n, n)
        ``M`` (coefficients of q̈), ``C`` (of q̇, speed-independent), ``G`` (of Ω q̇),
        ``K`` (of q), ``K_Omega_dot`` (of Ω̇ q), ``K_Omega2`` (of Ω² q); only the
        non-zero ones besides M, G and K, which are always present.
    F : sympy.Matrix, shape (n, 1)
        Generalised force, a function of the parameters and of ``phi``, ``Omega``, ``Omega_dot``.
    """

    model: EnergyModel
    dofs: tuple
    matrices: dict
    F: sp.Matrix

    def __getattr__(self, name):
        try:
            return self.__dict__["matrices"][name]
        except KeyError:
            raise AttributeError(name) from None


def _integrate(expr, length):
    """∫_0^L expr ds for an expression polynomial in s."""
    if length is None or expr == 0:
        return expr
    if not expr.has(s):
        return expr * length
    try:
        poly = sp.Poly(expr, s)
    except sp.PolynomialError:
        return sp.integrate(expr, (s, 0, length))
    return sum(c * length ** (k + 1) / (k + 1) for (k,), c in poly.terms())


@functools.lru_cache(maxsize=None)
def _s_coefficients(expr, length):
    """{power of s: coefficient} of a shape-function entry polynomial in s, or None where it is not polynomial.

    Cached: the entries are those of the interpolation's B, which a derivation reads twice (:func:`_algebra_of`,
    :func:`_quadratic_form`) and the elements of one interpolation share (the uniform and tapered shafts, the axial
    load); the returned dict is not to be changed."""
    if length is None or not expr.has(s):
        return {0: expr}
    try:
        return {k: c for (k,), c in sp.Poly(expr, s).terms()}
    except sp.PolynomialError:
        return None


def _s_terms(expr, length):
    """(power of s, coefficient) pairs of a coefficient of the energy density."""
    if length is None or not expr.has(s):
        return [(0, expr)]
    try:
        return [(k, c) for (k,), c in sp.Poly(expr, s).terms()]
    except sp.PolynomialError:
        raise DerivationError(f"a coefficient of the energy density is not polynomial in s: {expr}") from None


class _Operations:
    """The arithmetic of a derivation: on :class:`Algebra` elements where the algebra holds the model, else on
    SymPy expressions (the same steps, slower)."""

    def __init__(self, algebra):
        self.algebra = algebra
        if algebra.ok:
            self.element, self.expr = algebra.element, algebra.expr
            self.half = algebra.ring.domain(1, 2)
        else:
            self.element, self.expr = sp.sympify, canonical
            self.half = sp.Rational(1, 2)

    def symbol(self, x):
        return self.algebra.gen(x) if self.algebra.ok else x

    def diff(self, e, x):
        if not self.algebra.ok:
            return sp.diff(e, x)
        gen = self.algebra.gen(x)
        return e.diff(gen) if gen is not None else self.algebra.ring.zero

    def at_zero(self, e, x):
        if not self.algebra.ok:
            return e.subs(x, 0)
        gen = self.algebra.gen(x)
        return e.subs(gen, 0) if gen is not None else e

    def depends(self, e, x):
        return e.has(x) if not self.algebra.ok else self.diff(e, x) != 0

    def is_zero(self, e):
        return (self.expr(e) == 0) if not self.algebra.ok else e == 0

    def time_derivative(self, e):
        """d/dt of a coefficient that depends on t through phi(t), Omega(t) (and explicitly)."""
        if self.depends(e, Omega_dot_s):
            raise DerivationError(f"a coefficient of the Lagrangian depends on Omega_dot: {self.expr(e)}; energies may depend on phi and Omega only")
        return (self.diff(e, phi_s) * self.symbol(Omega_s) + self.diff(e, Omega_s) * self.symbol(Omega_dot_s)
                + self.diff(e, t))


def _algebra_of(B, H_jet, g_jet, length):
    """The :class:`Algebra` of a derivation's coefficients (B's entries by powers of s, the density's), or one
    whose ``ok`` is False where B is not polynomial in s."""
    exprs = [] if length is None else [length]
    for e in B:
        if e != 0:
            coefficients = _s_coefficients(e, length)
            if coefficients is None:
                return Algebra([sp.sin(s)])  # not polynomial in s: expressions throughout
            exprs += coefficients.values()
    for h in [*H_jet.values(), *g_jet]:
        if h != 0:
            exprs += [c for _, c in _s_terms(h, length)]
    return Algebra(exprs, symbols=(phi_s, Omega_s, Omega_dot_s, t))


def _quadratic_form(B, H_jet, g_jet, length, ops):
    """(H, g) of the element Lagrangian ½ xᵀ H x + gᵀ x, x = (q, q̇): ∫ Bᵀ h B ds and ∫ Bᵀ g_jet ds, as nested
    lists of ``ops``' elements.

    B (jet atoms × 2n) maps x to the jet; ``H_jet`` {(a, b): h_ab} and ``g_jet`` [g_a] are the density's
    coefficients, polynomials in s.  ∫ p q s^k ds of two polynomials is taken term by term,
    Σ p_i q_j L^(i+j+k+1)/(i+j+k+1), and cached."""
    m = B.cols
    if not ops.algebra.ok:
        return _quadratic_form_expressions(B, H_jet, g_jet, length)
    element = ops.element
    L_ = element(length) if length is not None else None
    one = {0: element(1)}
    coefficients = [[{k: element(c) for k, c in _s_coefficients(e, length).items()} if e != 0 else None
                     for e in B.row(a)] for a in range(B.rows)]

    @functools.lru_cache(maxsize=None)
    def integral(a, r, b, c, k):
        p, q = coefficients[a][r], coefficients[b][c] if b is not None else one
        if L_ is None:
            return p[0] * q[0]
        total = ops.algebra.ring.zero
        for i, pi in p.items():
            for j, qj in q.items():
                total += pi * qj * L_ ** (i + j + k + 1) * ops.algebra.ring.domain(1, i + j + k + 1)
        return total

    zero = ops.algebra.ring.zero
    H = [[zero] * m for _ in range(m)]
    g = [zero] * m
    for (a, b), h in H_jet.items():
        if h == 0:
            continue
        h_terms = [(k, element(c)) for k, c in _s_terms(h, length)]
        for r in range(m):
            if B[a, r] != 0:
                for c in range(r, m):
                    if B[b, c] != 0:
                        H[r][c] += sum((coef * integral(a, r, b, c, k) for k, coef in h_terms), zero)
    for a, ga in enumerate(g_jet):
        if ga != 0:
            g_terms = [(k, element(c)) for k, c in _s_terms(ga, length)]
            for r in range(m):
                if B[a, r] != 0:
                    g[r] += sum((coef * integral(a, r, None, None, k) for k, coef in g_terms), zero)
    # H is symmetric, h_ab = h_ba: H_rc = Σ h_ab ∫ B_ar B_bc ds = H_cr, so only c >= r was summed.
    for r in range(m):
        for c in range(r):
            H[r][c] = H[c][r]
    return H, g


def _quadratic_form_expressions(B, H_jet, g_jet, length):
    """:func:`_quadratic_form` on SymPy expressions, for shape functions the algebra cannot hold."""
    integral = functools.lru_cache(maxsize=None)(lambda expr: _integrate(expr, length))
    m = B.cols
    H = [[sp.Integer(0)] * m for _ in range(m)]
    g = [sp.Integer(0)] * m
    for (a, b), h in H_jet.items():
        if h != 0:
            for r in range(m):
                for c in range(m):
                    if B[a, r] != 0 and B[b, c] != 0:
                        H[r][c] += sum(coef * integral(sp.expand(B[a, r] * B[b, c] * s**k)) for k, coef in _s_terms(h, length))
    for a, ga in enumerate(g_jet):
        if ga != 0:
            for r in range(m):
                if B[a, r] != 0:
                    g[r] += sum(coef * integral(sp.expand(B[a, r] * s**k)) for k, coef in _s_terms(ga, length))
    return H, g


def derive_element(model: EnergyModel) -> ElementMatrices:
    """Element matrices and force vector of ``model`` through Lagrange's equations."""
    interp = model.interpolation
    n = len(interp.dofs)
    density = time_symbols(sp.expand(model.kinetic - model.strain + model.work))
    jet = field_jet(density, interp.fields)
    for atom, (_, _, nt) in jet.items():
        if nt > 1:
            raise DerivationError(f"{model.name}: {atom} has a second time derivative; energies may contain velocities only")
    for atom, (_, _, nt) in field_jet(model.work, interp.fields).items():
        if nt:
            raise DerivationError(f"{model.name}: the work W contains the velocity {atom}; W may depend on displacements only")
    atoms = sorted(jet, key=sp.default_sort_key)
    j = sp.symbols(f"j0:{len(atoms)}")
    g_jet, H_jet = _jet_coefficients(model.name, density.xreplace(dict(zip(atoms, j))), dict(zip(j, atoms)))

    # B maps x = (q, q̇) to the jet: each jet atom is d^ns/ds^ns N_i(s) times q (nt = 0) or q̇ (nt = 1).
    B = sp.zeros(len(atoms), 2 * n)
    for a, atom in enumerate(atoms):
        i, ns, nt = jet[atom]
        for k in range(n):
            B[a, k + nt * n] = _d_ds(interp.N[i, k], ns)

    ops = _Operations(_algebra_of(B, H_jet, g_jet, interp.length))
    H, g = _quadratic_form(B, H_jet, g_jet, interp.length, ops)
    return ElementMatrices(model, interp.dofs, *_split(model, H, g, n, ops))


def _jet_coefficients(name, dens, atoms):
    """(g_jet, H_jet) of a density quadratic in the jet symbols (``atoms``: {symbol: the field or derivative it
    stands for}): g_a = ∂dens/∂j_a and h_ab = ∂²dens/∂j_a∂j_b at j = 0, read off the terms of the expanded density (a
    term c j_a j_b gives c to h_ab and h_ba, c j_a² gives 2c to h_aa, c j_a gives c to g_a) instead of
    differentiating the whole density once for every pair.

    Raises
    ------
    DerivationError
        naming the model ``name``, for a density that is not a polynomial of degree at most 2 in the fields.
    """
    index = {x: a for a, x in enumerate(atoms)}
    g_terms, H_terms, degree = [[] for _ in atoms], {}, 0
    for term in sp.Add.make_args(dens):
        coefficient, monomial = term.as_independent(*atoms, as_Add=False)
        powers = [] if monomial == 1 else list(monomial.as_powers_dict().items())
        for x, k in powers:
            if x not in index or not (k.is_Integer and k > 0):
                raise DerivationError(f"{name}: the energies are not polynomial in the fields ({(x**k).xreplace(atoms)})")
        degree = max(degree, sum(int(k) for _, k in powers))
        powers = [(index[x], k) for x, k in powers]
        if len(powers) == 1 and powers[0][1] == 1:
            g_terms[powers[0][0]].append(coefficient)
        elif len(powers) == 1:
            H_terms.setdefault((powers[0][0],) * 2, []).append(2 * coefficient)
        elif len(powers) == 2:
            (a, _), (b, _) = powers
            H_terms.setdefault((a, b), []).append(coefficient)
            H_terms.setdefault((b, a), []).append(coefficient)
    if degree > 2:
        raise DerivationError(f"{name}: the energies are of degree {degree} in the fields; only quadratic energies give element matrices")
    return [sp.Add(*terms) for terms in g_terms], {ab: sp.Add(*terms) for ab, terms in H_terms.items()}


@functools.lru_cache(maxsize=None)
def _d_ds(expr, order):
    """d^order/ds^order of a shape function, cached: the elements of one interpolation share them."""
    return sp.diff(expr, s, order)


def _simplest(model, e, ops):
    """The entry ``e`` (an ``ops`` element) as it is emitted: with ``model.collect``, the sum of the monomials in
    those symbols times their factored coefficients, else factored whole, after ``model.substitutions``."""
    if ops.algebra.ok and model.collect and not model.substitutions:
        return sp.Add(*(mono * ops.algebra.factored(c) for mono, c in ops.algebra.collected(e, model.collect)))
    e = ops.expr(e)
    return factor_collected(canonical(e.subs(model.substitutions)) if model.substitutions else e, model.collect)


def _split(model, H, g, n, ops):
    """({name: matrix}, F) from H and g of the Lagrangian: Lagrange's equations, split by their dependence on the
    speed and acceleration (module docstring), each entry simplified."""
    cache = {}

    def simplest(e):
        # Symmetric, skew and repeated entries (the two bending planes, the nodes' blocks) are the same element up
        # to sign: each is simplified once.  The simplified form of -e is -(that of e): factoring and cancelling
        # move the sign into the numeric coefficient only.
        if not e:
            return sp.Integer(0)
        if e in cache:
            return cache[e]
        if -e in cache:
            return -cache[-e]
        cache[e] = _simplest(model, e, ops)
        return cache[e]

    def finish(entries):
        return sp.Matrix(n, n, [simplest(e) for e in entries])

    pairs = [(i, j) for i in range(n) for j in range(n)]
    dt = ops.time_derivative
    if any(ops.depends(H[n + i][n + j], x) for i, j in pairs for x in (Omega_s, phi_s, t)):
        raise DerivationError(f"{model.name}: the mass matrix depends on the spin or on time")
    D = [H[n + i][j] - H[i][n + j] + dt(H[n + i][n + j]) for i, j in pairs]
    Kall = [dt(H[n + i][j]) - H[i][j] for i, j in pairs]
    G = [ops.diff(e, Omega_s) for e in D]
    C = [ops.at_zero(e, Omega_s) for e in D]
    if not all(ops.is_zero(d - c - ops.symbol(Omega_s) * gg) for d, c, gg in zip(D, C, G)):
        raise DerivationError(f"{model.name}: the velocity terms are not affine in the speed Omega")
    K_Omega_dot = [ops.diff(e, Omega_dot_s) for e in Kall]
    rest = [e - ops.symbol(Omega_dot_s) * kd for e, kd in zip(Kall, K_Omega_dot)]
    K = [ops.at_zero(e, Omega_s) for e in rest]
    K_Omega2 = [ops.diff(ops.diff(r - k, Omega_s), Omega_s) * ops.half for r, k in zip(rest, K)]
    if not all(ops.is_zero(r - k - ops.symbol(Omega_s) ** 2 * k2) for r, k, k2 in zip(rest, K, K_Omega2)):
        raise DerivationError(f"{model.name}: the stiffness terms are not of the form K + Ω̇ K_Omega_dot + Ω² K_Omega2")
    M = [H[n + i][n + j] for i, j in pairs]
    F = sp.Matrix([simplest(g[i] - dt(g[n + i])) for i in range(n)])
    matrices = {"M": M, "C": C, "G": G, "K": K, "K_Omega_dot": K_Omega_dot, "K_Omega2": K_Omega2}
    matrices = {k: finish(v) for k, v in matrices.items()}
    return {k: v for k, v in matrices.items() if k in ("M", "G", "K") or v != sp.zeros(n, n)}, F
