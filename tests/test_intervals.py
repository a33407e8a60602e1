"""The statistics of the results: the paper's mean and t-interval, and the IQM with a
bootstrap stratified by seed."""
import numpy as np
import pytest
from scipy.stats import trim_mean

from benchmarl_mates.intervals import iqm_ci95, mean_ci95


def test_mean_ci95_is_student_t():
    assert mean_ci95([1.0]) == (1.0, 0.0)
    mean, ci = mean_ci95([1.0, 2.0, 3.0])  # sd 1, t(2) = 4.303 (tables give 3 decimals)
    assert mean == 2.0 and ci == pytest.approx(4.303 / 3 ** 0.5, rel=1e-4)
    values = [float(i % 2) for i in range(100)]  # sd 0.5025, t(99) = 1.984
    assert mean_ci95(values)[1] == pytest.approx(1.984 * 0.50252 / 10, rel=1e-3)


def test_iqm_is_the_mean_of_the_middle_half_of_all_episodes():
    # 8 values: the lowest and highest 2 are dropped, whichever seed they come from
    point, low, high = iqm_ci95([[0.0, 1.0, 2.0, 3.0], [4.0, 5.0, 6.0, 1000.0]])
    assert point == pytest.approx((2.0 + 3.0 + 4.0 + 5.0) / 4)
    assert low <= point <= high
    # an outlier moves the mean, not the IQM
    assert iqm_ci95([[1.0, 2.0, 3.0, 4.0, 1e6]])[0] == 3.0


def test_the_interval_resamples_within_each_seed():
    rng = np.random.default_rng(0)
    # two seeds far apart: a stratified resample keeps 30 episodes of each, so the IQM
    # stays near the middle; pooled resampling would swing with the seeds' shares
    seeds = [rng.normal(0.0, 0.1, 30), rng.normal(10.0, 0.1, 30)]
    point, low, high = iqm_ci95(seeds)
    assert point == pytest.approx(trim_mean(np.concatenate(seeds), 0.25))
    assert 4.0 < low < point < high < 6.0
    # reproducible, and narrower with more episodes of the same spread
    assert iqm_ci95(seeds) == (point, low, high)
    wide = iqm_ci95([rng.normal(0.0, 1.0, 10)])
    narrow = iqm_ci95([rng.normal(0.0, 1.0, 1000)])
    assert narrow[2] - narrow[1] < (wide[2] - wide[1]) / 3


def test_nothing_to_resample_gives_the_point():
    assert iqm_ci95([[100.0] * 30, [100.0] * 30]) == (100.0, 100.0, 100.0)
    assert iqm_ci95([[1.0], [2.0], [3.0]]) == (2.0, 2.0, 2.0)  # one episode per seed
    with pytest.raises(ValueError, match="at least one episode"):
        iqm_ci95([[], []])
