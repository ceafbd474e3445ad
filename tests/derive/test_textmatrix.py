"""The restricted matrix text format: every construct, and errors that name line and token."""

import builtins
import time

import pytest
import sympy as sp

from rotorgen.derive import textmatrix
from rotorgen.derive.textmatrix import MatrixFileError, parse_matrix_text

L, rho, A, Phi = sp.symbols("L rho A Phi", positive=True)
SYMBOLS = {"L": L, "rho": rho, "A": A, "Phi": Phi}


def parse(text):
    return parse_matrix_text(text, SYMBOLS, source="t.txt")


def test_entries_lets_comments_and_missing_zeros():
    m = parse("# a comment\n\nlet mu = rho*A   # trailing comment\nM[1,1] = mu*L\nM[2,3] = 2\n").matrices["M"]
    assert m == sp.Matrix([[rho * A * L, 0, 0], [0, 0, 2], [0, 0, 0]])


def test_numbers_are_exact():
    m = parse("M[1,1] = 38.5\nM[1,2] = 1.5e-3\nM[2,1] = 2E2\nM[2,2] = .25\n").matrices["M"]
    assert m == sp.Matrix([[sp.Rational(77, 2), sp.Rational(3, 2000)], [200, sp.Rational(1, 4)]])


@pytest.mark.parametrize("expr, expected", [
    ("2^3^2", sp.Integer(2) ** 9),             # right-associative
    ("2**3**2", sp.Integer(2) ** 9),
    ("-L^2", -(L**2)),                         # power binds tighter than unary minus
    ("L^-1", 1 / L),
    ("1 - 2 - 3", sp.Integer(-4)),             # left-associative
    ("12/4/3", sp.Integer(1)),
    ("(1 + Phi)^2*L", (1 + Phi) ** 2 * L),
    ("--L", L),
    ("+L", L),
    ("sqrt(4*L^2) + sin(pi/2) + cos(0)", 2 * L + 2),
])
def test_expressions(expr, expected):
    assert sp.simplify(parse(f"M[1,1] = {expr}").matrices["M"][0, 0] - expected) == 0


def test_symmetric_and_skew_fill_the_other_triangle():
    out = parse("symmetric M\nM[1,2] = L\nM[2,2] = 1\nskew G\nG[1,2] = rho\nG[2,1] = -rho\n").matrices
    assert out["M"] == sp.Matrix([[0, L], [L, 1]])
    assert out["G"] == sp.Matrix([[0, rho], [-rho, 0]])


def test_size_states_the_dimension():
    assert parse("size K 4\nK[1,1] = 1\n").matrices["K"].shape == (4, 4)


def test_lets_are_kept():
    assert parse("let mu = rho*A\nlet m = mu*L\n").lets == {"mu": rho * A, "m": rho * A * L}


def _error(text):
    with pytest.raises(MatrixFileError) as info:
        parse(text)
    return info.value


def test_unknown_symbol_names_line_column_and_suggests():
    err = _error("# c\nM[1,1] = 2*Ll\n")
    assert (err.line, err.column, err.token) == (2, 12, "Ll")
    msg = str(err)
    assert "t.txt" in msg and "unknown symbol 'Ll' at line 2, column 12" in msg and "did you mean 'L'?" in msg
    assert "known: A, L, Phi, rho" in msg


@pytest.mark.parametrize("text, line, token, expected", [
    ("M[1,1] = (L + 1", 1, "end of line", "')'"),
    ("\nM[1,1] = L +", 2, "end of line", "a number"),
    ("M[0,1] = 1", 1, "0", "1-based row index"),
    ("M[1 1] = 1", 1, "1", "','"),
    ("M(1,1) = 1", 1, "(", "'['"),
    ("M[1,1] = L L", 1, "L", "end of line"),
    ("M[1,1] = 3 $ 4", 1, "$", "a number"),
    ("let L = 2", 1, "L", "a new name"),
    ("size M x", 1, "x", "dimension"),
    ("M[1,1] = sqrt 2", 1, "2", "'(' after the function sqrt"),
])
def test_malformed_input(text, line, token, expected):
    err = _error(text)
    assert err.line == line and err.token == token
    assert expected in str(err) and f"line {line}" in str(err)


def test_symmetric_disagreement_is_an_error():
    err = _error("symmetric M\nM[1,2] = L\nM[2,1] = 2*L\n")
    assert "disagrees" in str(err) and err.line == 3


def test_skew_with_nonzero_diagonal_is_an_error():
    assert "not 0" in str(_error("skew G\nG[1,1] = L\n"))


def test_entry_given_twice_and_outside_size():
    assert "given twice" in str(_error("M[1,1] = 1\nM[1,1] = 2\n"))
    assert "outside the stated size" in str(_error("size M 2\nM[3,1] = 1\n"))


def test_python_is_never_evaluated(monkeypatch):
    """``__import__('os')`` is a parse error, and eval/exec/sympify are never called."""
    def forbidden(*args, **kwargs):
        raise AssertionError("the parser evaluated text")

    monkeypatch.setattr(builtins, "eval", forbidden)
    monkeypatch.setattr(builtins, "exec", forbidden)
    monkeypatch.setattr(sp, "sympify", forbidden)
    monkeypatch.setattr(sp, "parse_expr", forbidden, raising=False)
    for text in ("M[1,1] = __import__('os')", "M[1,1] = __import__(os).system(1)", "M[1,1] = L.__class__"):
        with pytest.raises(MatrixFileError):
            parse(text)
    assert parse("M[1,1] = 2*L").matrices["M"][0, 0] == 2 * L
    source = open(textmatrix.__file__, encoding="utf-8").read()
    for name in ("eval(", "exec(", "sympify(", "parse_expr("):
        assert name not in source


# --- input bombs: each refused by a named limit before anything is evaluated -------------------------------


def _refused_fast(text, limit):
    start = time.perf_counter()
    with pytest.raises(MatrixFileError) as info:
        parse(text)
    elapsed = time.perf_counter() - start
    err = info.value
    assert elapsed < 2.0, f"{elapsed:.2f} s"  # well under 1 s on a quiet machine; generous for a loaded one
    assert f"the limit is {limit} = " in str(err) and "t.txt" in str(err)
    assert err.line is not None and err.column is not None
    return err


@pytest.mark.parametrize("expr, limit", [
    ("9**9**9**9", "MAX_EXPONENT"),                       # 9**(9**9): an exponent of 387,420,489
    ("10^10^10", "MAX_EXPONENT"),
    ("L^17", "MAX_EXPONENT"),
    ("L^2^2^2", "MAX_POWER_TOWER"),
    ("1e999999999", "MAX_DECIMAL_EXPONENT"),
    ("9" * 10_000, "MAX_NUMBER_LENGTH"),
    ("(" * 10_000 + "L" + ")" * 10_000, "MAX_NESTING"),  # no RecursionError
    ("(" * 10_000, "MAX_NESTING"),
    ("-" * 10_000 + "L", "MAX_NESTING"),
    ("sqrt(" * 5_000 + "L" + ")" * 5_000, "MAX_NESTING"),
    ("((10^16)^16)^16", "MAX_CONSTANT_DIGITS"),         # 10^4096, built from small exponents
    ("*".join(["9" * 99] * 10), "MAX_CONSTANT_DIGITS"),
    ("+".join(["L"] * 15_000), "MAX_LINE_TOKENS"),
    ("L+" * 60_000 + "L", "MAX_LINE_LENGTH"),
])
def test_expression_bombs_are_refused_fast_with_the_limit_named(expr, limit):
    err = _refused_fast(f"M[1,1] = {expr}", limit)
    assert err.line == 1


@pytest.mark.parametrize("text, limit", [
    ("\n".join(f"let a{i} = L" for i in range(300_000)), "MAX_TEXT_LENGTH"),
    ("\n".join(f"let a{i} = " + "+".join(["L"] * 2_000) for i in range(50)), "MAX_TEXT_TOKENS"),
    ("size M 100000000", "MAX_MATRIX_SIZE"),
    ("M[100000,100000] = 1", "MAX_MATRIX_SIZE"),
])
def test_text_bombs_are_refused_fast_with_the_limit_named(text, limit):
    _refused_fast(text, limit)


def test_expressions_at_the_limits_are_read():
    m = parse("M[1,1] = L^16 + 2^3^2 + 1e300/1e299 + " + "(" * 90 + "L" + ")" * 90).matrices["M"]
    assert m[0, 0] == L**16 + 512 + 10 + L
