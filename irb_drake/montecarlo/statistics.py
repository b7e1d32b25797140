"""The study's statistics: exact order statistics of a quantile with distribution-free confidence intervals from
binomial ranks, and rates with Wilson score intervals."""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

#: Confidence level of every interval in the report, and its normal quantile (for Wilson's intervals).
CONFIDENCE = 0.95
_Z = 1.959963984540054
#: Tail quantile reported beside the median.
TAIL = 0.99


def quantile_ranks(n: int, p: float, confidence: float = CONFIDENCE) -> tuple[int, int | None, int | None]:
    """1-based ranks of the ``p`` quantile of n values and of its confidence interval's bounds.

    The estimate is rank ``ceil(n p)``.  With B the binomial distribution of n trials of probability p (the count
    of values below the quantile), the lower bound is the order statistic of the largest rank l with
    ``P(B < l) <= (1 - confidence) / 2`` and the upper one of the smallest rank u with
    ``P(B >= u) <= (1 - confidence) / 2``: ``P(X_(l) <= x_p <= X_(u)) >= confidence`` for any continuous
    distribution.  None where no rank qualifies (n too small for the level on that side).
    """
    if n <= 0:
        raise ValueError("no values")
    alpha = (1.0 - confidence) / 2.0
    estimate = min(n, max(1, math.ceil(n * p - 1e-12)))
    # P(B < l) = cdf(l - 1): the largest l in 1..n with cdf(l - 1) <= alpha
    l_rank = int(stats.binom.ppf(alpha, n, p))  # the smallest k with cdf(k) >= alpha
    while l_rank >= 1 and stats.binom.cdf(l_rank - 1, n, p) > alpha:
        l_rank -= 1
    while l_rank + 1 <= n and stats.binom.cdf(l_rank, n, p) <= alpha:
        l_rank += 1
    # P(B >= u) = sf(u - 1): the smallest u in 1..n with sf(u - 1) <= alpha
    u_rank = int(stats.binom.isf(alpha, n, p)) + 1
    while u_rank - 1 >= 1 and stats.binom.sf(u_rank - 2, n, p) <= alpha:
        u_rank -= 1
    while u_rank <= n and stats.binom.sf(u_rank - 1, n, p) > alpha:
        u_rank += 1
    return estimate, (l_rank if l_rank >= 1 else None), (u_rank if u_rank <= n else None)


def quantile_interval(values: np.ndarray, p: float) -> tuple[float, float, float]:
    """The ``p`` quantile of ``values`` and its confidence interval (:func:`quantile_ranks`), NaN where none."""
    x = np.sort(np.asarray(values, dtype=float))
    if len(x) == 0:
        return math.nan, math.nan, math.nan
    estimate, lo, hi = quantile_ranks(len(x), p)
    return float(x[estimate - 1]), (float(x[lo - 1]) if lo else math.nan), (float(x[hi - 1]) if hi else math.nan)


def rate_interval(successes: int, n: int) -> tuple[float, float, float]:
    """A proportion and its Wilson score interval."""
    if n == 0:
        return math.nan, math.nan, math.nan
    p = successes / n
    centre = (p + _Z**2 / (2 * n)) / (1 + _Z**2 / n)
    half = _Z / (1 + _Z**2 / n) * math.sqrt(p * (1 - p) / n + _Z**2 / (4 * n * n))
    return p, max(0.0, centre - half), min(1.0, centre + half)
