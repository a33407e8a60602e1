"""Intervals of held-out episodes, from scipy.

- ``mean_ci95(values)``: the paper's mean and 95% Student-t interval over episodes.
- ``iqm_ci95(by_seed)``: what RL researchers compare methods across seeds with (Agarwal
  et al. 2021, rliable; marl-eval, which BenchMARL's ``eval_results`` uses): the
  interquartile mean (the mean of the middle 50%, ``scipy.stats.trim_mean(x, 0.25)``) with
  a 95% percentile interval from a bootstrap *stratified by seed*: each seed's episodes
  are resampled within that seed (``scipy.stats.bootstrap`` on one sample per seed), so
  every seed keeps its weight in each resample.
"""
from __future__ import annotations

import math
from typing import Sequence, Tuple

import numpy as np
from scipy.stats import bootstrap, trim_mean
from scipy.stats import t as student_t

#: bootstrap resamples of ``iqm_ci95`` (rliable's default is 2,000 for point CIs)
RESAMPLES = 2_000


def mean_ci95(values: Sequence[float]) -> Tuple[float, float]:
    """Mean and the half-width of its 95% Student-t confidence interval (0 for one value)."""
    n = len(values)
    mean = sum(values) / n
    if n < 2:
        return mean, 0.0
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    return mean, float(student_t.ppf(0.975, n - 1)) * sd / math.sqrt(n)


def iqm_ci95(by_seed: Sequence[Sequence[float]], seed: int = 0) -> Tuple[float, float, float]:
    """``(IQM, low, high)`` of the episodes of all seeds pooled; ``by_seed`` holds one list of
    episode values per seed. The interval is a percentile bootstrap stratified by seed
    (``RESAMPLES`` resamples, reproducible by ``seed``); a seed with one episode is that
    episode in every resample, and the interval is the point itself where no resample can
    differ."""
    samples = [np.asarray(values, dtype=float) for values in by_seed if len(values)]
    if not samples:
        raise ValueError("iqm_ci95 needs at least one episode value")
    pooled = np.concatenate(samples)
    point = float(trim_mean(pooled, 0.25))
    resampled = [s for s in samples if len(s) > 1]
    fixed = np.concatenate([s for s in samples if len(s) == 1] or [np.empty(0)])
    if not resampled or np.all(pooled == pooled[0]):
        return point, point, point

    def pooled_iqm(*resamples: np.ndarray, axis: int = -1) -> np.ndarray:
        constant = np.broadcast_to(fixed, (*resamples[0].shape[:-1], len(fixed)))
        return trim_mean(np.concatenate([*resamples, constant], axis=-1), 0.25, axis=-1)

    result = bootstrap(resampled, pooled_iqm, n_resamples=RESAMPLES, method="percentile",
                       vectorized=True, random_state=np.random.default_rng(seed))
    low, high = result.confidence_interval
    return point, float(low), float(high)
