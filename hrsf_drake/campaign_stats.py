"""The statistics of a campaign report: confidence intervals of means and of their differences and
ratios, and the exact upper bound on a per-episode probability from a count.

Standard library and numpy only (no scipy): Student's t quantile by the Cornish-Fisher expansion in
1/df (Abramowitz and Stegun 26.7.5; within 1e-3 of the exact value for df >= 3), the binomial
upper bound by bisection on the exact binomial tail.
"""

from __future__ import annotations

import dataclasses
import math
from statistics import NormalDist

import numpy as np


def t_quantile(p: float, df: float) -> float:
    """The p-quantile of Student's t with `df` degrees of freedom (df = inf: the normal's)."""
    z = NormalDist().inv_cdf(p)
    if math.isinf(df):
        return z
    if df < 1:
        raise ValueError(f"df: must be >= 1, got {df}")
    g1 = (z ** 3 + z) / 4
    g2 = (5 * z ** 5 + 16 * z ** 3 + 3 * z) / 96
    g3 = (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / 384
    g4 = (79 * z ** 9 + 776 * z ** 7 + 1482 * z ** 5 - 1920 * z ** 3 - 945 * z) / 92160
    return z + g1 / df + g2 / df ** 2 + g3 / df ** 3 + g4 / df ** 4


@dataclasses.dataclass(frozen=True)
class Estimate:
    value: float
    low: float
    high: float

    def text(self, fmt: str = ".2f", scale: float = 1.0, unit: str = "") -> str:
        if not math.isfinite(self.value):
            return "—"
        v, lo, hi = (scale * x for x in (self.value, self.low, self.high))
        if not (math.isfinite(lo) and math.isfinite(hi)):
            return f"{v:{fmt}}{unit}"
        return f"{v:{fmt}}{unit} [{lo:{fmt}}, {hi:{fmt}}]"


NAN_ESTIMATE = Estimate(math.nan, math.nan, math.nan)


def mean_ci(values, level: float = 0.95) -> Estimate:
    """The mean with its two-sided t confidence interval (NaN bounds for fewer than 2 values)."""
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if len(x) == 0:
        return NAN_ESTIMATE
    mean = float(np.mean(x))
    if len(x) < 2:
        return Estimate(mean, math.nan, math.nan)
    half = t_quantile(0.5 + level / 2, len(x) - 1) * float(np.std(x, ddof=1)) / math.sqrt(len(x))
    return Estimate(mean, mean - half, mean + half)


def welch_difference(a, b, level: float = 0.95) -> Estimate:
    """mean(a) - mean(b) with Welch's t interval (unequal variances, Welch-Satterthwaite df)."""
    a = np.asarray([v for v in a if math.isfinite(v)], dtype=float)
    b = np.asarray([v for v in b if math.isfinite(v)], dtype=float)
    if len(a) == 0 or len(b) == 0:
        return NAN_ESTIMATE
    diff = float(np.mean(a) - np.mean(b))
    if len(a) < 2 or len(b) < 2:
        return Estimate(diff, math.nan, math.nan)
    va, vb = np.var(a, ddof=1) / len(a), np.var(b, ddof=1) / len(b)
    se = math.sqrt(va + vb)
    if se == 0:
        return Estimate(diff, diff, diff)
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    half = t_quantile(0.5 + level / 2, df) * se
    return Estimate(diff, diff - half, diff + half)


def reduction_ci(values, reference, level: float = 0.95, resamples: int = 2000,
                 seed: int = 0) -> Estimate:
    """The relative reduction (mean(ref) - mean(x)) / mean(ref), with a percentile bootstrap
    interval (each group resampled on its own, a fixed seed: the report is reproducible)."""
    x = np.asarray([v for v in values if math.isfinite(v)], dtype=float)
    r = np.asarray([v for v in reference if math.isfinite(v)], dtype=float)
    if len(x) == 0 or len(r) == 0 or np.mean(r) == 0:
        return NAN_ESTIMATE
    value = float((np.mean(r) - np.mean(x)) / np.mean(r))
    if len(x) < 2 or len(r) < 2:
        return Estimate(value, math.nan, math.nan)
    rng = np.random.default_rng(seed)
    mx = rng.choice(x, size=(resamples, len(x))).mean(axis=1)
    mr = rng.choice(r, size=(resamples, len(r))).mean(axis=1)
    ratios = (mr - mx) / mr
    alpha = (1 - level) / 2
    return Estimate(value, float(np.quantile(ratios, alpha)), float(np.quantile(ratios, 1 - alpha)))


def _binomial_cdf(k: int, n: int, p: float) -> float:
    """P(X <= k) for X ~ Binomial(n, p), summed in log space."""
    if p <= 0:
        return 1.0
    if p >= 1:
        return 1.0 if k >= n else 0.0
    log_p, log_q = math.log(p), math.log1p(-p)
    terms = [math.lgamma(n + 1) - math.lgamma(i + 1) - math.lgamma(n - i + 1) + i * log_p
             + (n - i) * log_q for i in range(k + 1)]
    top = max(terms)
    return min(1.0, math.exp(top) * sum(math.exp(t - top) for t in terms))


def clopper_pearson_upper(k: int, n: int, level: float = 0.95) -> float:
    """The exact one-sided upper confidence bound on a probability from k events in n trials:
    the p at which P(X <= k) = 1 - level (k = 0: 1 - (1 - level)^(1/n), about 3/n at 95 %)."""
    if n <= 0:
        return math.nan
    if not 0 <= k <= n:
        raise ValueError(f"k: must be in [0, {n}], got {k}")
    if k == n:
        return 1.0
    alpha = 1 - level
    if k == 0:
        return 1 - alpha ** (1 / n)
    low, high = k / n, 1.0
    for _ in range(200):
        mid = (low + high) / 2
        if _binomial_cdf(k, n, mid) > alpha:
            low = mid
        else:
            high = mid
    return (low + high) / 2
