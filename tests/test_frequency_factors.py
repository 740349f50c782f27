"""Tests of the Eq. (37) frequency-factor enumeration.

References: an independent brute force over a box of integer coefficient
vectors filtered by the forms printed in Eq. (37) (Section 3 of the paper), and
a hand count of each row of Eq. (37).
"""
from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from motorlink.errors import DesignError
from motorlink.perturbation.frequency_factors import (
    FAMILIES,
    SOURCES,
    FrequencyFactor,
    canonical_sign,
    format_combination,
    frequency_factors,
)


def _is_eq37(v: tuple[int, ...], N: int) -> bool:
    """Membership in Eq. (37), written from the printed forms, not from the generator.

    With a = coefficient of Omega0, c = of Omega1, b = of the omegas and
    |b| its 1-norm, Eq. (37) holds exactly these (up to an overall sign):
    a=0: (c in 1..2N, b=0) | (|c| in 1..N, |b|=1) | (c=0, |b|=2);
    a=1: (c=0, b=0) | (c=0, |b|=1) | (|c| in 1..2N, b=0) | (c=0, |b|=2)
         | (|c| in 1..N, |b|=1).
    """
    a, c, b = v[0], v[1], v[2:]
    if a < 0 or (a == 0 and (c < 0 or (c == 0 and next((x for x in b if x), 0) < 0))):
        v = tuple(-x for x in v)
        a, c, b = v[0], v[1], v[2:]
    nb = sum(abs(x) for x in b)
    if any(abs(x) > 2 for x in b):
        return False
    if a == 0:
        return (nb == 0 and 1 <= c <= 2 * N) or (nb == 1 and 1 <= abs(c) <= N) or (c == 0 and nb == 2)
    if a == 1:
        return (
            (c == 0 and nb in (0, 1, 2))
            or (nb == 0 and 1 <= abs(c) <= 2 * N)
            or (nb == 1 and 1 <= abs(c) <= N)
        )
    return False


def _brute_force(n: int, N: int) -> set[tuple[int, ...]]:
    out = set()
    for v in itertools.product(range(-1, 2), range(-2 * N - 1, 2 * N + 2), *[range(-3, 4)] * n):
        if any(v) and _is_eq37(v, N):
            out.add(canonical_sign(v))
    return out


def test_enumeration_matches_brute_force_n2_k3():
    ff = frequency_factors(2, 3)
    keys = [f.coefficients for f in ff]
    assert len(keys) == len(set(keys)), "a factor is counted more than once"
    assert set(keys) == _brute_force(2, 3)


@pytest.mark.parametrize("n,N", [(1, 1), (1, 4), (3, 2)])
def test_enumeration_matches_brute_force_other_sizes(n, N):
    assert {f.coefficients for f in frequency_factors(n, N)} == _brute_force(n, N)


def test_count_by_rows_of_eq37_hand_count():
    # n = 2, N = 3, counted by hand row by row of Eq. (37):
    # m*Omega1 (m = 1..2N) 6; k*Omega1 ± omega_r 3*2*2 = 12; omega_r ± omega_i
    # (2w1, 2w2, w1+w2, w1-w2) 4; Omega0 1; Omega0 ± omega_r 4; Omega0 ± m*Omega1 12;
    # Omega0 ± 2 omega_r 4; Omega0 ± w1 ± w2 4; Omega0 ± (omega_r ± k Omega1) 24.
    assert len(frequency_factors(2, 3)) == 6 + 12 + 4 + 1 + 4 + 12 + 4 + 4 + 24 == 71


def test_values_against_direct_evaluation():
    W0, W1, w = 50.0, 4.8, np.array([47.0, 153.0])
    for f in frequency_factors(2, 3):
        a, c, b1, b2 = f.coefficients
        assert f.value(W0, W1, w) == pytest.approx(a * W0 + c * W1 + b1 * w[0] + b2 * w[1], abs=1e-12)
    # over the crank cycle: one value per row
    f = next(f for f in frequency_factors(2, 3) if f.expression == "Omega0 - Omega1")
    np.testing.assert_allclose(f.value(W0, W1, np.ones((5, 2))), np.full(5, 45.2))


def test_expressions_families_and_sources():
    ff = {f.expression: f for f in frequency_factors(2, 3)}
    assert ff["Omega0 - Omega1"].family == "Omega0±k*Omega1"
    assert "Omega0±(k±p)*Omega1" in ff["Omega0 - Omega1"].families
    assert ff["2*Omega1"].families == ("k*Omega1", "(k±p)*Omega1")
    assert ff["6*Omega1"].family == "(k±p)*Omega1"  # k + p = 2N only from the quadratic term
    assert SOURCES["F0Dk"] in ff["3*Omega1"].sources
    assert SOURCES["F0Dk"] not in ff["6*Omega1"].sources
    assert ff["Omega0 - 2*omega1"].family == "Omega0±2*omega_r"
    assert ff["Omega0 - 2*omega1"].sources == (SOURCES["K0e23"],)
    assert ff["Omega0 + omega2"].sources == (SOURCES["K01213"],)
    assert ff["omega1 - omega2"].family == "omega_r±omega_i"
    assert ff["Omega0"].family == "Omega0"
    assert ff["Omega0 + 3*Omega1 - omega2"].family == "Omega0±(omega_r±k*Omega1)"
    assert {f.family for f in ff.values()} == set(FAMILIES)
    assert "omega1" not in ff and "omega2" not in ff  # omega_r alone is the secular term


def test_format_combination_examples():
    assert format_combination((0, 10, -1)) == "10*Omega1 - omega1"
    assert format_combination((1, -1, 0)) == "Omega0 - Omega1"
    assert format_combination((1, 0, -2, 1)) == "Omega0 - 2*omega1 + omega2"


@settings(max_examples=25, deadline=None)
@given(n=st.integers(1, 3), N=st.integers(1, 4))
def test_no_duplicates_up_to_sign_and_canonical(n, N):
    ff = frequency_factors(n, N)
    keys = [f.coefficients for f in ff]
    assert len(set(keys)) == len(keys)
    assert all(canonical_sign(k) == k for k in keys)
    assert all(any(k) for k in keys)


@pytest.mark.parametrize("n,N,field", [(0, 3, "n_modes"), (2, 0, "kmax"), (2, 1.5, "kmax"), (-1, 2, "n_modes")])
def test_bad_input(n, N, field):
    with pytest.raises(DesignError, match=field):
        frequency_factors(n, N)


def test_factor_validation():
    with pytest.raises(DesignError, match="all zero"):
        FrequencyFactor((0, 0, 0), "0", "Omega0", ())
    f = frequency_factors(2, 1)[0]
    with pytest.raises(DesignError, match="omegas"):
        f.value(50, 4.8, [1.0, 2.0, 3.0])
