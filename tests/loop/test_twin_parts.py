"""The twin's compiled parts (loop.twin_parts) against the numpy they replace."""

import numpy as np
import pytest

from stewart_fapc.loop import twin_parts


@pytest.mark.parametrize("n", [0, 1, 7, 8, 9, 15, 16, 49, 127, 128, 129, 300, 1000])
def test_pairwise_sum_is_numpys_add_reduce_bit_for_bit(n):
    # Magnitudes over 24 decades: any other order of the additions shows in the last bits.
    rng = np.random.default_rng(n)
    for _ in range(200):
        row = rng.standard_normal(n + 5) * 10.0 ** rng.integers(-12, 12, n + 5)
        got = twin_parts.pairwise_sum(row, 2, n)
        assert got == float(np.add.reduce(row[2:2 + n])), n


def test_pairwise_sum_is_a_check_of_non_finite_and_huge_values():
    row = np.ones(49)
    assert twin_parts.pairwise_sum(row, 0, 49) == 49.0
    for bad in (np.nan, np.inf, -np.inf):
        row[17] = bad
        assert not abs(twin_parts.pairwise_sum(row, 0, 49)) < 1e10
