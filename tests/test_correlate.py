"""postproc.correlate.binned_correlations: exact binned sums, the same on one thread or several."""
import numpy as np

from postproc.bootstrap import origin_sectors
from postproc.correlate import binned_correlations


def _case(seed=3, T=90, G=37, n_bins=4):
    rng = np.random.default_rng(seed)
    bins = np.clip(np.cumsum(rng.integers(-1, 2, (T, G)), axis=0) // 6 + 2, -1, n_bins - 1)  # grains change bin
    bins[rng.random((T, G)) < 0.05] = -1  # excluded origins
    x, y = rng.normal(size=(T, G)), rng.normal(size=(T, G))
    return bins, x, y


def _brute(bins, left, right, lag, b):
    T = bins.shape[0]
    sel = bins[: T - lag] == b
    return float(np.sum((left[: T - lag] * right[lag:])[sel]))


def test_sums_are_exact_and_independent_of_threads():
    bins, x, y = _case()
    groups = np.random.default_rng(1).permutation(bins.shape[1]) % 5
    accs = [[(1.0, 0, 0)], [(2.0, 0, 1), (-1.0, 1, 0)]]  # <x x'>, 2 <x y'> - <y x'>
    out = [binned_correlations(bins, [x, y], [x, y], accs, 4, 30, 12, groups, 5, block=32, threads=n)
           for n in (1, 3)]
    for a, b in zip(*out):
        assert np.array_equal(a, b)  # each group is summed alone: bit for bit the same
    total, per_group, visits = out[0]
    for b in range(4):
        for lag in (0, 1, 17, 30):
            want = _brute(bins, x, x, lag, b)
            assert abs(total[b, 0, lag] - want) < 1e-9 * (1 + abs(want))
            want = 2 * _brute(bins, x, y, lag, b) - _brute(bins, y, x, lag, b)
            assert abs(total[b, 1, lag] - want) < 1e-9 * (1 + abs(want))
        assert visits[b] == np.count_nonzero((bins == b).any(0))
    np.testing.assert_allclose(per_group.sum(0), total[..., :13], rtol=1e-10, atol=1e-9)


def test_gap_free_tail_sums_are_exact_and_independent_of_threads():
    bins, x, _ = _case(seed=5)
    bins = np.where(bins < 0, 0, bins)  # no excluded origin: a right field of ones takes the tail-sum path
    ones = np.ones_like(x)
    groups = np.random.default_rng(2).permutation(bins.shape[1]) % 4
    accs = [[(1.0, 0, 1)], [(1.0, 0, 0)]]  # sum of x(t) over origins with t + tau < T; <x x'>
    out = [binned_correlations(bins, [x, ones], [x, ones], accs, 4, 25, 25, groups, 4, block=32, threads=n)
           for n in (1, 2)]
    for a, b in zip(*out):
        assert np.array_equal(a, b)
    total = out[0][0]
    T = bins.shape[0]
    for b in range(4):
        for lag in (0, 9, 25):
            want = float(np.sum(x[: T - lag][bins[: T - lag] == b]))
            assert abs(total[b, 0, lag] - want) < 1e-9 * (1 + abs(want))
            want = _brute(bins, x, x, lag, b)
            assert abs(total[b, 1, lag] - want) < 1e-9 * (1 + abs(want))


def test_threads_must_be_a_positive_integer():
    import pytest

    bins, x, y = _case(T=20, G=5)
    groups = np.arange(5) % 2
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="threads"):
            binned_correlations(bins, [x], [x], [[(1.0, 0, 0)]], 4, 5, 5, groups, 2, threads=bad)


def test_origin_sectors_are_contiguous_sectors_of_the_angle_at_each_origin():
    theta = np.array([[np.nan, 0.1, 2 * np.pi - 1e-9],
                      [7.0, -0.2, 0.0],
                      [-3.0, np.pi / 2 + 1e-9, 4.0]])  # 7 rad = 0.72 rad; -3 rad = 3.28 rad; unknown: sector 0
    assert origin_sectors(theta, 4).tolist() == [[0, 0, 3], [0, 3, 0], [2, 1, 2]]
    assert (origin_sectors(theta, 1) == 0).all()


def test_groups_per_origin_give_the_sums_of_each_groups_origins_alone():
    """A (T, G) group per origin: each group's sums are those of its own origins alone (the others excluded), the
    totals and visits those of the plain kernel, and the numbers bit for bit the same on 1 or 3 threads."""
    bins, x, y = _case(seed=7)
    og = np.random.default_rng(4).integers(0, 3, bins.shape)
    accs = [[(1.0, 0, 0)], [(2.0, 0, 1), (-1.0, 1, 0)]]
    out = [binned_correlations(bins, [x, y], [x, y], accs, 4, 30, 12, og, 3, block=32, threads=n) for n in (1, 3)]
    for a, b in zip(*out):
        assert np.array_equal(a, b)
    total, per_group, visits = out[0]
    plain = binned_correlations(bins, [x, y], [x, y], accs, 4, 30, 12, np.zeros(bins.shape[1], int), 1, block=32)
    np.testing.assert_allclose(total, plain[0], rtol=1e-10, atol=1e-9)
    assert np.array_equal(visits, plain[2])
    assert per_group.shape == (3, 4, 2, 13)
    for k in range(3):
        alone = binned_correlations(np.where(og == k, bins, -1), [x, y], [x, y], accs, 4, 30, 12,
                                    np.zeros(bins.shape[1], int), 1, block=32)[0]
        np.testing.assert_allclose(per_group[k], alone[..., :13], rtol=1e-10, atol=1e-9)
    import pytest

    with pytest.raises(ValueError, match="shape"):
        binned_correlations(bins, [x], [x], [[(1.0, 0, 0)]], 4, 5, 5, og[1:], 3)
    with pytest.raises(ValueError, match="0..2"):
        binned_correlations(bins, [x], [x], [[(1.0, 0, 0)]], 4, 5, 5, og + 1, 3)
