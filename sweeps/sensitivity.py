"""First-order sensitivity of a sweep's output to its inputs (the ranking of ``sweep assess``).

:func:`first_order_index` estimates the first-order (main-effect) Sobol' index of one input
from the cases as they were drawn (binning estimator, bootstrap interval);
:func:`group_inputs` picks the inputs of a group of cases to rank: those that vary, each once,
categorical ones included, nuisance inputs (seeds) apart.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

__all__ = ["NUISANCE_PATTERN", "MAX_CATEGORIES", "first_order_index", "group_inputs"]

#: Inputs whose values mean nothing of their own (random seeds, draw indices): left out of the
#: sensitivity ranking unless named in ``inputs``.
NUISANCE_PATTERN = re.compile(r"(^|_)(seed|sample)$")
#: A text input with more values than this is not a category (a list written as text, an id).
MAX_CATEGORIES = 20


def first_order_index(
    x: Any,
    y: Any,
    categorical: bool | None = None,
    n_bins: int | None = None,
    n_boot: int = 200,
    confidence: float = 0.95,
    seed: int = 0,
) -> dict[str, Any]:
    """First-order (main-effect) Sobol' index S = Var(E[Y | X]) / Var(Y) of one input, by the
    binning estimator, with a bootstrap interval.

    The cases are put into bins of X (each value of a categorical X; else ``n_bins``
    equal-count bins, default ``clip(round(sqrt(n) / 2), 2, 32)``), E[Y | X] is estimated by
    each bin's mean, and the between-bin share of the variance is corrected for the bins'
    sampling noise as in an analysis of variance (the adjusted eta^2,
    ``1 - (SS_within / (n - B)) / (SS_total / (n - 1))``; Saltelli et al. 2008, Global
    Sensitivity Analysis, 4.3; Plischke 2010, Reliab. Eng. Syst. Saf. 95, 354).  It needs no
    particular design of the draws (any random, LHS or Sobol' sample of independent inputs),
    which a pick-freeze estimator does.  The interval is the percentile interval of
    ``n_boot`` bootstrap resamples of the cases (the bins kept).

    Parameters
    ----------
    x : array_like, shape (n,)
        The input's value per case (numbers, or any labels for a categorical input).
    y : array_like, shape (n,)
        The output per case (a peak, or an exceedance indicator 0/1); NaN cases are dropped.
    categorical : bool, optional
        Default: x is categorical unless it is numeric with more than ``MAX_CATEGORIES`` values.
    n_bins : int, optional
    n_boot : int, default 200
    confidence : float, default 0.95
    seed : int, default 0
        Seed of the bootstrap's resampling (the result is reproducible).

    Returns
    -------
    dict
        ``S1``, ``S1_ci_low``, ``S1_ci_high``, ``n``, ``n_bins``, ``categorical``; S1 NaN
        where y does not vary or fewer than 2 bins hold cases.
    """
    yy = np.asarray(y, dtype=float)
    xs = pd.Series(np.asarray(x, dtype=object) if not isinstance(x, pd.Series) else x.to_numpy(dtype=object))
    keep = np.isfinite(yy) & xs.notna().to_numpy()
    yy, xs = yy[keep], xs[keep].reset_index(drop=True)
    n = yy.size
    num = pd.to_numeric(xs, errors="coerce")
    numeric = bool(num.notna().all()) and n > 0
    if categorical is None:
        categorical = not (numeric and num.nunique() > MAX_CATEGORIES)
    if categorical:
        codes, uniq = pd.factorize(xs, sort=False)
        nb = len(uniq)
    else:
        nb = int(n_bins or np.clip(round(math.sqrt(n) / 2), 2, 32))
        ranks = num.rank(method="first").to_numpy() - 1
        codes = np.minimum((ranks * nb / n).astype(int), nb - 1)
    out = {"S1": math.nan, "S1_ci_low": math.nan, "S1_ci_high": math.nan, "n": int(n), "n_bins": int(nb)}
    out["categorical"] = bool(categorical)
    if n < 3 or nb < 2 or np.ptp(yy) == 0:
        return out
    rng = np.random.default_rng(seed)
    w = np.vstack([np.ones(n), rng.multinomial(n, np.full(n, 1.0 / n), size=n_boot)])  # row 0: the sample
    yc = yy - yy.mean()  # centred for accuracy; the index does not depend on the shift
    s = _adjusted_eta2(w, codes, yc, nb)
    out["S1"] = float(s[0])
    a = (1.0 - confidence) / 2
    boot = s[1:][np.isfinite(s[1:])]
    if boot.size:
        out["S1_ci_low"], out["S1_ci_high"] = (float(v) for v in np.quantile(boot, [a, 1 - a]))
    return out


def _adjusted_eta2(w: np.ndarray, codes: np.ndarray, y: np.ndarray, nb: int) -> np.ndarray:
    """The adjusted between-bin share of the variance of y for each row of case weights w."""
    m = w.shape[0]
    idx = codes[None, :] + nb * np.arange(m)[:, None]
    cnt = np.bincount(idx.ravel(), w.ravel(), minlength=m * nb).reshape(m, nb)
    s1 = np.bincount(idx.ravel(), (w * y).ravel(), minlength=m * nb).reshape(m, nb)
    n = w.sum(axis=1)
    tot1 = s1.sum(axis=1)
    tot2 = (w * y * y).sum(axis=1)
    sst = tot2 - tot1**2 / n
    with np.errstate(invalid="ignore", divide="ignore"):
        ssb = np.where(cnt > 0, s1**2 / np.where(cnt > 0, cnt, 1), 0.0).sum(axis=1) - tot1**2 / n
        b = (cnt > 0).sum(axis=1)
        ssw = sst - ssb
        s = 1.0 - (ssw / (n - b)) / (sst / (n - 1))
    return np.where((sst > 0) & (b >= 2) & (n > b), s, np.nan)


def group_inputs(cases: pd.DataFrame, inputs: Sequence[str], named: bool) -> tuple[list[str], list[str]]:
    """The inputs that vary over ``cases`` (one group), one column per input (the same input in
    another unit, or one-to-one with it, kept once), text columns with more than
    :data:`MAX_CATEGORIES` values dropped; and, apart, the nuisance inputs (seeds) unless
    ``named``."""
    keep, nuisance, codes_seen = [], [], []
    for inp in inputs:
        s = cases[inp]
        if s.nunique(dropna=True) < 2:
            continue
        numeric = pd.api.types.is_numeric_dtype(s) and not pd.api.types.is_bool_dtype(s)
        if not numeric and s.nunique(dropna=True) > MAX_CATEGORIES:
            continue
        if not named and NUISANCE_PATTERN.search(inp):
            nuisance.append(inp)
            continue
        if numeric and s.nunique(dropna=True) > MAX_CATEGORIES:
            key = ("rank", s.rank(method="average").to_numpy(dtype=float))  # the same input in another unit
        else:
            key = ("codes", pd.factorize(s, sort=True)[0])
        if any(k == key[0] and _same_input(key, (k, c)) for k, c in codes_seen):
            continue
        codes_seen.append(key)
        keep.append(inp)
    return keep, nuisance


def _same_input(a: tuple, b: tuple) -> bool:
    if a[0] == "rank":
        r, q = a[1], b[1]
        return bool(np.array_equal(r, q) or np.array_equal(r, len(r) + 1 - q))
    return _one_to_one(a[1], b[1])


def _one_to_one(a: np.ndarray, b: np.ndarray) -> bool:
    pairs = pd.DataFrame({"a": a, "b": b}).drop_duplicates()
    return bool(pairs["a"].is_unique and pairs["b"].is_unique)
