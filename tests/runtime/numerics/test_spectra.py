"""The spectra of periodic orbits as a continuation sees them: real_form's eigenvalues are the multipliers it was
given (by construction of 1×1 and 2×2 blocks), split_trivial leaves a conjugate pair together."""

import numpy as np
import pytest

from rotorgen.runtime.errors import ContinuationError
from rotorgen.runtime.numerics.spectra import bialternate_product, real_form, split_trivial, undo_root


def test_real_form_has_the_multipliers_as_eigenvalues_and_refuses_a_lone_complex_one():
    mu = np.array([0.5 + 0.2j, -0.3, 0.5 - 0.2j, 1.1, -0.7 + 0.1j, -0.7 - 0.1j])
    Phi = real_form(mu)
    assert Phi.dtype == float and Phi.shape == (6, 6)
    assert np.sort_complex(np.linalg.eigvals(Phi)) == pytest.approx(np.sort_complex(mu), abs=1e-14)
    with pytest.raises(ContinuationError, match="not closed under conjugation"):
        real_form(np.array([0.5 + 0.2j, 0.5 + 0.2j]))


def test_split_trivial_takes_the_real_multiplier_nearest_to_one():
    """The phase shift's multiplier of a real monodromy is real: a complex one nearer to 1 must stay with its
    conjugate (else real_form, and the stability tests after it, see an unpaired value)."""
    trivial, rest = split_trivial([0.5, 0.96, 0.99 + 0.001j, 0.99 - 0.001j, -0.2])
    assert trivial == 0.96
    assert sorted(rest, key=lambda z: (z.real, z.imag)) == [-0.2, 0.5, 0.99 - 0.001j, 0.99 + 0.001j]
    assert np.all(np.diff(np.abs(rest)) <= 0)  # by decreasing modulus
    assert real_form(rest).shape == (4, 4)
    assert split_trivial([0.3 + 0.1j, 0.3 - 0.1j])[0] in (0.3 + 0.1j, 0.3 - 0.1j)  # no real one: the nearest


def test_undo_root_gives_back_the_bialternate_product():
    """The Neimark–Sacker test of six multipliers is sign·|∏_{i<j}(μ_i μ_j − 1)|^(1/15); undo_root returns the
    product itself over scale^15 (multiplied out by hand below), keeps the sign and a zero, and stays finite where
    the power would overflow."""
    mu = np.array([0.5 + 0.2j, -0.3, 0.5 - 0.2j, 1.1, -0.7 + 0.1j, -0.7 - 0.1j])
    product = np.prod([mu[i] * mu[j] - 1 for i in range(6) for j in range(i + 1, 6)]).real
    f = bialternate_product(mu, lambda a, b: a * b - 1.0)
    assert undo_root(f, 15, 0.5) == pytest.approx(product / 0.5**15, rel=1e-12)
    assert undo_root(-f, 15, 0.5) == pytest.approx(-product / 0.5**15, rel=1e-12)
    assert undo_root(0.0, 15, 0.5) == 0.0 and undo_root(-0.3, 1, 0.5) == -0.3
    assert undo_root(1e3, 10**6, 1.0) == pytest.approx(np.exp(700.0))


def test_split_trivial_keeps_the_rest_conjugate_closed_at_a_double_multiplier_at_one():
    """At a fold of the cycles the trivial multiplier and the critical one meet at 1 (a Jordan block), which a
    computed monodromy can return as a close pair 1 ± iε (here the eigenvalues of [[1, 1], [−ε², 1]], 1 ± iε): the
    trivial one is taken from the pair and the rest is still closed under conjugation (real_form accepts it)."""
    eps = 1e-8
    mu = np.linalg.eigvals(np.block([[np.array([[1.0, 1.0], [-eps**2, 1.0]]), np.zeros((2, 1))],
                                     [np.zeros((1, 2)), np.array([[0.25]])]]))
    assert np.count_nonzero(np.abs(mu.imag) > 0) == 2  # the double root computed as a complex pair
    trivial, rest = split_trivial(mu)
    assert abs(trivial - 1) <= 2 * eps and rest.size == 2
    assert np.all(rest.imag == 0) and rest[0].real == pytest.approx(1.0, abs=2 * eps) and rest[1] == pytest.approx(0.25)
    assert np.allclose(np.sort(np.linalg.eigvals(real_form(rest))), np.sort(rest.real))
