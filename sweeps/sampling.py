"""Random axes of a grid: the ``[random]`` table, its distributions and its draws.

A grid's ``[random]`` table (beside ``[product]`` and ``[[zip]]``) names inputs by the same
dotted case paths and gives each a distribution::

    [random]
    samples = 2000            # draws per point of the other axes
    seed = 2027               # same seed: same draws
    method = "sobol"          # "random" | "lhs" | "sobol" (scrambled)
    "vehicle.speed_mph"  = {distribution = "normal", mean = 60, std = 5, low = 40, high = 75}
    "vehicle.weight_kip" = {distribution = "lognormal", mean = 55, std = 15}
    "surface.road_class" = {distribution = "choice", values = ["A", "B", "C"], weights = [0.3, 0.5, 0.2]}

:func:`parse_random` validates such a table before anything is computed and returns a
:class:`RandomSpec`; :func:`draw` gives the values of a range of sample indices.

Settings
--------
``samples`` (int >= 1, required)
    Draws per point of the other axes (the first round of an adaptive run).
``seed`` (int >= 0, required)
    Fixes every draw.
``method`` ("random", default | "lhs" | "sobol")
    ``random``: independent draws from numpy's ``Generator`` (PCG64); ``lhs``: Latin
    hypercube (``scipy.stats.qmc.LatinHypercube``, points placed at random within their
    strata); ``sobol``: scrambled Sobol' points (``scipy.stats.qmc.Sobol``, LMS + digital
    shift).
``block_size`` (``lhs`` and ``sobol`` only; default 1024)
    Size of the blocks in which the design is built (see *Blocks* below); a power of two
    for ``sobol``.  It is part of the sequence's identity, like the seed.
``common_random_numbers`` (bool, default false)
    Reuse the same draws at every point of the product/zip axes (comparisons between the
    points, e.g. between bridges, then have less variance).  Without it each point gets
    its own independent draws.
``target_ci_halfwidth`` (float in (0, 0.5)) with ``max_samples`` (int >= samples)
    Adaptive rounds: after each round the run is extended (:func:`next_total`) until every
    exceedance probability's 95 % interval has at most this half-width, or
    ``max_samples`` draws have been made.  One is refused without the other.

Every other key is a random axis: a dotted case path (quoted, or as TOML dotted/nested
keys) whose value is a distribution table.

Distributions
-------------
=============  =========================================================================
``uniform``    ``low``, ``high`` (low < high): uniform on [low, high].
``normal``     ``mean``, ``std`` (> 0), optionally ``low`` and/or ``high``: the normal
               N(mean, std^2) truncated to [low, high] (mean and std are those of the
               normal *before* truncation).
``lognormal``  ``mean``, ``std`` (> 0) **of the variable itself** (not of its
               logarithm): sigma^2 = ln(1 + (std/mean)^2), mu = ln(mean) - sigma^2/2;
               optionally truncated by ``low``/``high``.
``choice``     ``values`` (a non-empty list of distinct values of any type), optionally
               ``weights`` (one per value, >= 0, not all 0; normalised; default equal).
``integers``   ``low``, ``high`` (integers, low < high): every integer from low to high,
               **both included**, equally likely (like the grid's ranges, whose stop is
               included).
``empirical``  One of: ``values`` with ``probabilities`` (a discrete distribution);
               ``edges`` (n + 1 increasing bin edges) with ``probabilities`` (a measured
               histogram: uniform within each bin); or ``file``, a CSV (path relative to
               the grid file) with a header row, ``#`` comment lines allowed, and either a
               ``value`` column or ``low`` and ``high`` columns (bins, increasing, not
               overlapping), and a ``probability`` or a ``count`` column.  Probabilities
               must sum to 1 within 0.5 % (a printed table's rounding) and are
               normalised; counts are normalised.  Values are in the unit of the key.
=============  =========================================================================

Continuous draws are rounded to 12 significant digits (and kept within their
distribution's bounds), like the grid's range values, so that a case's id does not depend
on the last bit of a library's inverse CDF.

Allowed ranges
--------------
The case schema, not this module, knows what each input allows.  :func:`parse_random`
takes ``ranges``, a mapping from dotted path to what the path allows: a
:class:`bridgevib.errors.Interval` (``lo``, ``hi``, ``lo_open``, ``hi_open``, ``integer``),
a 2-tuple ``(lo, hi)`` (closed ends; ``None`` or an infinity for no bound), or a
set/frozenset/list of allowed values (categorical keys).  A distribution that can produce a
value outside its key's range is refused, with a suggestion where one helps (an untruncated
normal speed, which could go negative: truncate it).  A path missing from ``ranges`` is not checked, unless
``require_known=True``, which refuses it as naming no input.

Blocks, extension and laziness
------------------------------
Draw ``i`` is the same whatever the total number of samples, so a longer run extends a
shorter one (an adaptive round, a ``samples`` raised, ``--resume``) and never redraws.
The sample indices are cut into fixed blocks of ``block_size`` (1024 for ``random``,
fixed); block ``k`` is generated from its own seed, ``SeedSequence(seed, spawn_key=(method,
point, k))``, alone:

* ``random``: each axis has its own stream per block (keyed also by its path), so adding
  or removing an axis does not change the draws of the others;
* ``lhs``: each block is a Latin hypercube of ``block_size`` points: in every dimension each
  of the ``block_size`` strata [j/B, (j+1)/B) holds exactly one point of the block;
* ``sobol``: each block is the first ``block_size`` (= 2^m) points of its own scrambled
  Sobol' sequence, a (t, m, d)-net: each 1-D stratum [j/2^m, (j+1)/2^m) holds exactly one
  point, and so does each of the 2^m boxes [a/2^p, (a+1)/2^p) x [b/2^(m-p), ...) of the
  first two dimensions.  The blocks are independent randomisations (replicates).

So drawing samples ``start .. stop`` costs O(stop - start + block_size) time and memory,
whatever ``start`` is (sample 10^8 needs only its own block).  A run whose size is a
multiple of ``block_size`` is fully stratified; the last block of another run is part of
a design, still unbiased (every point of a randomised LHS or scrambled net is uniform on
[0, 1)^d) but not balanced.  For ``lhs`` and ``sobol`` the set of axes and their order
(file order) are part of the design: changing them changes the draws.

Points of the other axes: with ``common_random_numbers`` the draws do not depend on the
point (and equal those of a grid without other axes); without it, pass each point's stable
key (any str or int: e.g. the canonical JSON of its fixed axis values), so that adding
points to a grid does not change the draws of the existing ones.

The exact sequences depend on numpy's PCG64 and ``random()`` (stable across numpy
versions) and, for ``lhs`` and ``sobol``, on scipy's implementations: record
``RandomSpec.describe()`` (it holds the versions) with the results.
"""

from __future__ import annotations

import copy
import csv
import hashlib
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from bridgevib.errors import Interval

from .errors import GridError
from .grid import flatten

__all__ = [
    "METHODS",
    "DISTRIBUTIONS",
    "SETTINGS",
    "DEFAULT_BLOCK_SIZE",
    "Distribution",
    "Uniform",
    "Normal",
    "LogNormal",
    "Choice",
    "Integers",
    "Empirical",
    "RandomSpec",
    "parse_random",
    "parse_distribution",
    "uniforms",
    "draw",
    "sample",
    "AdaptiveStep",
    "next_total",
    "binomial_interval",
]

METHODS = ("random", "lhs", "sobol")
DISTRIBUTIONS = ("uniform", "normal", "lognormal", "choice", "integers", "empirical")
SETTINGS = ("samples", "seed", "method", "block_size", "common_random_numbers", "target_ci_halfwidth", "max_samples")
#: Block size of the ``random`` method (fixed) and default of ``lhs`` and ``sobol``.
DEFAULT_BLOCK_SIZE = 1024
_MAX_BLOCK = 2**20
_METHOD_TAG = {"random": 1, "lhs": 2, "sobol": 3}
_U_EPS = 2.0**-53  # uniforms are kept in [eps, 1 - eps]: no infinite inverse CDF
_SIG_DIGITS = 12
_PROB_SUM_RTOL = 5e-3


# --------------------------------------------------------------------------- ranges
def _as_range(path: str, r: Any) -> Interval | frozenset | None:
    if r is None or isinstance(r, Interval):
        return r
    if isinstance(r, tuple) and len(r) == 2:
        lo = -math.inf if r[0] is None else float(r[0])
        hi = math.inf if r[1] is None else float(r[1])
        return Interval(lo, hi)
    if isinstance(r, (set, frozenset, list)):
        return frozenset(_key(v) for v in r)
    raise TypeError(f"ranges[{path!r}]: expected an Interval, a (lo, hi) tuple or a set of values, got {r!r}")


def _num(x: float) -> str:
    if x == math.inf:
        return "inf"
    if x == -math.inf:
        return "-inf"
    return f"{x:g}"


def _key(v: Any) -> Any:
    """A hashable stand-in of a TOML value, for comparing values."""
    import json

    if isinstance(v, (dict, list)):
        return json.dumps(v, sort_keys=True)
    if isinstance(v, float) and v.is_integer():
        return int(v)
    return v


# --------------------------------------------------------------------------- distributions
def _clip_u(u: np.ndarray) -> np.ndarray:
    return np.clip(np.asarray(u, dtype=float), _U_EPS, 1.0 - _U_EPS)


def _round_sig(x: np.ndarray, digits: int = _SIG_DIGITS) -> np.ndarray:
    """Round to ``digits`` significant digits with correctly rounded IEEE operations only."""
    x = np.asarray(x, dtype=float)
    out = x.copy()
    nz = np.isfinite(x) & (x != 0)
    if not nz.any():
        return out
    e = np.floor(np.log10(np.abs(x[nz]))).astype(int)
    j = digits - 1 - e  # decimals to keep
    v = x[nz]
    r = np.empty_like(v)
    pos = j >= 0
    m = 10.0 ** np.minimum(j[pos], 300)
    r[pos] = np.rint(v[pos] * m) / m
    m = 10.0 ** (-j[~pos])
    r[~pos] = np.rint(v[~pos] / m) * m
    out[nz] = r
    return out


@dataclass(frozen=True, eq=False)
class Distribution:
    """A random axis: the dotted case ``path`` and how its values are distributed.

    Subclasses give :meth:`ppf` (inverse CDF on uniforms in (0, 1)), :meth:`support` and
    :meth:`describe`.
    """

    path: str

    kind = ""

    def ppf(self, u: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def support(self) -> tuple[float, float, bool, bool] | None:
        """``(lo, hi, lo_closed, hi_closed)`` of a numeric distribution; None for ``choice``."""
        raise NotImplementedError  # pragma: no cover

    @property
    def integer_valued(self) -> bool:
        return False

    def describe(self) -> dict:  # pragma: no cover - abstract
        raise NotImplementedError

    def text(self) -> str:
        d = self.describe()
        args = ", ".join(f"{k}={v!r}" for k, v in d.items() if k not in ("distribution", "path"))
        return f"{d['distribution']}({args})"


@dataclass(frozen=True, eq=False)
class Uniform(Distribution):
    """Uniform on [low, high]."""

    low: float = 0.0
    high: float = 1.0
    kind = "uniform"

    def ppf(self, u):
        x = self.low + _clip_u(u) * (self.high - self.low)
        return np.clip(_round_sig(x), self.low, self.high)

    def support(self):
        return (self.low, self.high, True, True)

    def describe(self):
        return {"distribution": "uniform", "low": self.low, "high": self.high}


def _truncated_standard_normal(u: np.ndarray, a: float, b: float) -> np.ndarray:
    """Inverse CDF of the standard normal truncated to [a, b] (infinite ends allowed),
    increasing in u: ``scipy.stats.truncnorm(a, b).ppf``, which keeps its precision in either
    tail."""
    from scipy.stats import truncnorm

    return np.clip(truncnorm(a, b).ppf(_clip_u(u)), a, b)


def _normal_mass(a: float, b: float) -> float:
    """The standard normal's probability on [a, b], from the tail nearer to it."""
    from scipy.stats import norm

    return float(norm.sf(a) - norm.sf(b)) if a > 0 else float(norm.cdf(b) - norm.cdf(a))


@dataclass(frozen=True, eq=False)
class Normal(Distribution):
    """Normal N(mean, std^2), truncated to [low, high] when given (None: no bound)."""

    mean: float = 0.0
    std: float = 1.0
    low: float | None = None
    high: float | None = None
    kind = "normal"

    def _ab(self):
        a = -math.inf if self.low is None else (self.low - self.mean) / self.std
        b = math.inf if self.high is None else (self.high - self.mean) / self.std
        return a, b

    def ppf(self, u):
        a, b = self._ab()
        x = _round_sig(self.mean + self.std * _truncated_standard_normal(u, a, b))
        lo = -np.inf if self.low is None else self.low
        hi = np.inf if self.high is None else self.high
        return np.clip(x, lo, hi)

    def support(self):
        lo = -math.inf if self.low is None else self.low
        hi = math.inf if self.high is None else self.high
        return (lo, hi, self.low is not None, self.high is not None)

    def describe(self):
        d = {"distribution": "normal", "mean": self.mean, "std": self.std}
        if self.low is not None:
            d["low"] = self.low
        if self.high is not None:
            d["high"] = self.high
        return d


@dataclass(frozen=True, eq=False)
class LogNormal(Distribution):
    """Lognormal of the given mean and standard deviation of the variable; truncated to
    [low, high] when given."""

    mean: float = 1.0
    std: float = 1.0
    low: float | None = None
    high: float | None = None
    kind = "lognormal"

    @property
    def sigma(self) -> float:
        """Standard deviation of ln(x)."""
        return math.sqrt(math.log1p((self.std / self.mean) ** 2))

    @property
    def mu(self) -> float:
        """Mean of ln(x)."""
        return math.log(self.mean) - 0.5 * self.sigma**2

    def _ab(self):
        s, m = self.sigma, self.mu
        a = -math.inf if not self.low else (math.log(self.low) - m) / s
        b = math.inf if self.high is None else (math.log(self.high) - m) / s
        return a, b

    def ppf(self, u):
        a, b = self._ab()
        x = _round_sig(np.exp(self.mu + self.sigma * _truncated_standard_normal(u, a, b)))
        lo = 0.0 if self.low is None else self.low
        hi = np.inf if self.high is None else self.high
        x = np.clip(x, lo, hi)
        if self.low is None or self.low == 0:
            x = np.where(x > 0, x, np.nextafter(0.0, 1.0))  # pragma: no branch - underflow guard
        return x

    def support(self):
        lo = 0.0 if not self.low else self.low
        hi = math.inf if self.high is None else self.high
        return (lo, hi, bool(self.low), self.high is not None)

    def describe(self):
        d = {"distribution": "lognormal", "mean": self.mean, "std": self.std}
        if self.low is not None:
            d["low"] = self.low
        if self.high is not None:
            d["high"] = self.high
        return d


def _values_array(values: tuple) -> np.ndarray:
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        if all(isinstance(v, int) for v in values):
            return np.array(values, dtype=np.int64)
        return np.array(values, dtype=float)
    a = np.empty(len(values), dtype=object)
    a[:] = list(values)
    return a


def _discrete_index(u: np.ndarray, cum: np.ndarray) -> np.ndarray:
    idx = np.searchsorted(cum, _clip_u(u), side="right")
    return np.minimum(idx, cum.size - 1)


@dataclass(frozen=True, eq=False)
class Choice(Distribution):
    """One of ``values`` with probabilities ``weights / sum(weights)``."""

    values: tuple = ()
    weights: tuple = ()
    kind = "choice"

    @property
    def probabilities(self) -> np.ndarray:
        w = np.asarray(self.weights, dtype=float)
        return w / w.sum()

    def ppf(self, u):
        cum = np.cumsum(self.probabilities)
        cum[-1] = 1.0
        return _values_array(self.values)[_discrete_index(u, cum)]

    def support(self):
        return None

    @property
    def integer_valued(self) -> bool:
        return all(isinstance(v, int) and not isinstance(v, bool) for v in self.values)

    def describe(self):
        return {"distribution": "choice", "values": list(self.values), "weights": list(self.weights)}


@dataclass(frozen=True, eq=False)
class Integers(Distribution):
    """Every integer from ``low`` to ``high`` (both included), equally likely."""

    low: int = 0
    high: int = 1
    kind = "integers"

    def ppf(self, u):
        k = self.low + np.floor(_clip_u(u) * (self.high - self.low + 1.0)).astype(np.int64)
        return np.clip(k, self.low, self.high)

    def support(self):
        return (float(self.low), float(self.high), True, True)

    @property
    def integer_valued(self) -> bool:
        return True

    def describe(self):
        return {"distribution": "integers", "low": self.low, "high": self.high}


@dataclass(frozen=True, eq=False)
class Empirical(Distribution):
    """A measured distribution: discrete ``values`` with ``probabilities``, or a histogram
    (bins ``lows[k]`` .. ``highs[k]``, uniform within each bin)."""

    values: tuple | None = None
    lows: tuple | None = None
    highs: tuple | None = None
    probabilities: tuple = ()
    file: str | None = None
    file_sha256: str | None = None
    kind = "empirical"

    @property
    def is_histogram(self) -> bool:
        return self.values is None

    def _cum(self) -> np.ndarray:
        p = np.asarray(self.probabilities, dtype=float)
        cum = np.cumsum(p / p.sum())
        cum[-1] = 1.0
        return cum

    def ppf(self, u):
        # a histogram's inverse CDF by hand: scipy.stats.rv_histogram(...).ppf agrees to 1e-15,
        # but its last bit differs, and after the rounding to 12 significant digits one of the
        # 2400 draws of grids/serviceability.toml's axle load (71.3914191242) would change
        cum = self._cum()
        uu = _clip_u(u)
        if not self.is_histogram:
            return _values_array(self.values)[_discrete_index(uu, cum)]
        k = _discrete_index(uu, cum)
        p = np.diff(np.concatenate([[0.0], cum]))
        lo, hi = np.asarray(self.lows, dtype=float), np.asarray(self.highs, dtype=float)
        frac = np.clip((uu - (cum[k] - p[k])) / p[k], 0.0, 1.0)
        x = _round_sig(lo[k] + frac * (hi[k] - lo[k]))
        return np.clip(x, lo[k], hi[k])

    def support(self):
        if self.is_histogram:
            return (float(min(self.lows)), float(max(self.highs)), True, True)
        v = [float(x) for x in self.values]
        return (min(v), max(v), True, True)

    @property
    def integer_valued(self) -> bool:
        return not self.is_histogram and all(isinstance(v, int) for v in self.values)

    def describe(self):
        d: dict[str, Any] = {"distribution": "empirical"}
        if self.file is not None:
            d["file"] = self.file
            d["file_sha256"] = self.file_sha256
        if self.is_histogram:
            d["lows"], d["highs"] = list(self.lows), list(self.highs)
        else:
            d["values"] = list(self.values)
        d["probabilities"] = list(self.probabilities)
        return d


# --------------------------------------------------------------------------- the spec
@dataclass(frozen=True, eq=False)
class RandomSpec:
    """A parsed, validated ``[random]`` table (see the module docstring).

    Attributes
    ----------
    samples : int
        Draws per point of the other axes (the first round of an adaptive run).
    seed : int
    method : {"random", "lhs", "sobol"}
    block_size : int
        Samples per block (fixed 1024 for ``random``).
    common_random_numbers : bool
    target_ci_halfwidth : float or None
    max_samples : int or None
    axes : tuple of Distribution
        In file order.
    file : str
        The grid file, for messages.
    """

    samples: int
    seed: int
    method: str = "random"
    block_size: int = DEFAULT_BLOCK_SIZE
    common_random_numbers: bool = False
    target_ci_halfwidth: float | None = None
    max_samples: int | None = None
    axes: tuple[Distribution, ...] = field(default_factory=tuple)
    file: str = "grid"

    @property
    def paths(self) -> tuple[str, ...]:
        return tuple(a.path for a in self.axes)

    @property
    def dimension(self) -> int:
        return len(self.axes)

    @property
    def adaptive(self) -> bool:
        return self.target_ci_halfwidth is not None

    def axis(self, path: str) -> Distribution:
        for a in self.axes:
            if a.path == path:
                return a
        raise KeyError(path)

    def describe(self) -> dict:
        """JSON-ready description (for the dataset's metadata), with the library versions
        that fix the sequences."""
        import scipy

        return {
            "samples": self.samples,
            "seed": self.seed,
            "method": self.method,
            "block_size": self.block_size,
            "common_random_numbers": self.common_random_numbers,
            "target_ci_halfwidth": self.target_ci_halfwidth,
            "max_samples": self.max_samples,
            "axes": {a.path: a.describe() for a in self.axes},
            "numpy": np.__version__,
            "scipy": scipy.__version__,
        }


# --------------------------------------------------------------------------- parsing
def _err(file, parameter, value, allowed, context, message=None):
    return GridError(file, parameter, value, allowed, context, message)


def _number(file, ctx, name, v, integer=False) -> float | int:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise _err(file, name, v, "an integer" if integer else "a number", ctx)
    if integer:
        if isinstance(v, float) and not v.is_integer():
            raise _err(file, name, v, "an integer", ctx)
        return int(v)
    if not math.isfinite(v):
        raise _err(file, name, v, "a finite number", ctx)
    return float(v)


_PARAMS = {
    "uniform": ({"low", "high"}, set()),
    "normal": ({"mean", "std"}, {"low", "high"}),
    "lognormal": ({"mean", "std"}, {"low", "high"}),
    "choice": ({"values"}, {"weights"}),
    "integers": ({"low", "high"}, set()),
    "empirical": (set(), {"values", "edges", "probabilities", "file"}),
}


def _check_params(file, ctx, kind, spec):
    req, opt = _PARAMS[kind]
    known = req | opt | {"distribution"}
    for k in spec:
        if k not in known:
            raise _err(file, k, spec[k], f"a parameter of '{kind}' ({', '.join(sorted(req | opt))})", ctx)
    for k in sorted(req):
        if k not in spec:
            raise _err(file, k, None, f"given: '{kind}' needs {', '.join(sorted(req))}", ctx)


def _bounds(file, ctx, spec, kind):
    low = _number(file, ctx, "low", spec["low"]) if "low" in spec else None
    high = _number(file, ctx, "high", spec["high"]) if "high" in spec else None
    if low is not None and high is not None and not low < high:
        raise _err(file, "high", spec["high"], f"> low = {spec['low']!r}", ctx)
    return low, high


def _probabilities(file, ctx, name, p, n, normalise_counts=False) -> tuple:
    if not isinstance(p, list) or not p:
        raise _err(file, name, p, f"a list of {n} numbers", ctx)
    if len(p) != n:
        raise _err(file, name, p, f"a list of {n} numbers, one per value (got {len(p)})", ctx)
    vals = [_number(file, ctx, name, x) for x in p]
    if any(x < 0 for x in vals):
        raise _err(file, name, p, "non-negative", ctx)
    s = sum(vals)
    if not s > 0:
        raise _err(file, name, p, "not all zero", ctx)
    if not normalise_counts and abs(s - 1.0) > _PROB_SUM_RTOL:
        raise _err(file, name, p, f"probabilities summing to 1 (within {_PROB_SUM_RTOL:g}); they sum to {s:.6g}", ctx)
    return tuple(x / s for x in vals)


def _read_histogram_csv(file, ctx, grid_dir: Path, name: Any):
    if not isinstance(name, str) or not name:
        raise _err(file, "file", name, "a CSV file name (relative to the grid file)", ctx)
    path = (grid_dir / name) if not Path(name).is_absolute() else Path(name)
    if not path.is_file():
        raise _err(file, "file", name, f"an existing CSV file (looked for {path})", ctx)
    raw = path.read_bytes()
    lines = [ln for ln in raw.decode("utf-8-sig").splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    rows = list(csv.DictReader(lines))
    if not rows:
        raise _err(file, "file", name, "a CSV with a header row and at least one data row", ctx)
    cols = {c.strip() for c in rows[0] if c is not None}
    has_value = "value" in cols
    has_bins = {"low", "high"} <= cols
    wcol = "probability" if "probability" in cols else ("count" if "count" in cols else None)
    if has_value == has_bins or wcol is None:
        raise _err(
            file,
            "file",
            name,
            "a CSV with a 'value' column or 'low' and 'high' columns, and a 'probability' or a 'count' column; "
            f"its columns are {sorted(cols)}",
            ctx,
        )

    def num(row, c, i):
        s = (row.get(c) or "").strip()
        try:
            v = float(s)
        except ValueError:
            raise _err(file, f"file {name}, row {i + 1}, column '{c}'", s, "a number", ctx) from None
        if not math.isfinite(v):
            raise _err(file, f"file {name}, row {i + 1}, column '{c}'", s, "a finite number", ctx)
        return v

    rows = [{k.strip(): v for k, v in r.items() if k is not None} for r in rows]
    w = [num(r, wcol, i) for i, r in enumerate(rows)]
    probs = _probabilities(file, ctx, f"file {name}: column '{wcol}'", w, len(w), normalise_counts=wcol == "count")
    sha = hashlib.sha256(raw).hexdigest()
    if has_value:
        vals = [num(r, "value", i) for i, r in enumerate(rows)]
        vals = [int(v) if v.is_integer() else v for v in vals]
        return {"values": tuple(vals), "probabilities": probs, "file": name, "file_sha256": sha}
    lows = [num(r, "low", i) for i, r in enumerate(rows)]
    highs = [num(r, "high", i) for i, r in enumerate(rows)]
    _check_bins(file, ctx, f"file {name}", lows, highs)
    return {"lows": tuple(lows), "highs": tuple(highs), "probabilities": probs, "file": name, "file_sha256": sha}


def _check_bins(file, ctx, name, lows, highs):
    for i, (a, b) in enumerate(zip(lows, highs, strict=True)):
        if not a < b:
            raise _err(file, f"{name}: bin {i + 1}", [a, b], "low < high", ctx)
        if i and a < highs[i - 1]:
            raise _err(
                file,
                f"{name}: bin {i + 1}",
                [a, b],
                f"bins in increasing order, not overlapping (the previous ends at {highs[i - 1]:g})",
                ctx,
            )


def parse_distribution(
    path: str, spec: Any, *, file: str | Path = "grid", grid_dir: str | Path | None = None
) -> Distribution:
    """One random axis' distribution table -> :class:`Distribution` (validated, but not
    against the key's allowed range: :func:`parse_random` does that)."""
    file = str(file)
    ctx = f'[random] "{path}"'
    if not isinstance(spec, dict):
        raise _err(
            file, path, spec, 'a distribution table such as {distribution = "uniform", low = 0, high = 1}', "[random]"
        )
    if "distribution" not in spec:
        every = {"distribution"}.union(*(r | o for r, o in _PARAMS.values()))
        for k in spec:
            if k not in every:
                raise _err(file, k, spec[k], "a key of a distribution table (" + ", ".join(sorted(every)) + ")", ctx)
        raise _err(file, "distribution", None, "given: one of " + ", ".join(repr(d) for d in DISTRIBUTIONS), ctx)
    kind = spec["distribution"]
    if kind not in DISTRIBUTIONS:
        raise _err(file, "distribution", kind, "one of " + ", ".join(repr(d) for d in DISTRIBUTIONS), ctx)
    _check_params(file, ctx, kind, spec)
    if kind == "uniform":
        low, high = _bounds(file, ctx, spec, kind)
        return Uniform(path, low, high)
    if kind in ("normal", "lognormal"):
        mean = _number(file, ctx, "mean", spec["mean"])
        std = _number(file, ctx, "std", spec["std"])
        if not std > 0:
            raise _err(file, "std", spec["std"], "> 0", ctx)
        low, high = _bounds(file, ctx, spec, kind)
        if kind == "normal":
            d = Normal(path, mean, std, low, high)
            what = "normal"
        else:
            if not mean > 0:
                raise _err(file, "mean", spec["mean"], "> 0 (a lognormal variable is positive)", ctx)
            if low is not None and low < 0:
                raise _err(file, "low", spec["low"], ">= 0 (a lognormal variable is positive)", ctx)
            if high is not None and not high > 0:
                raise _err(file, "high", spec["high"], "> 0 (a lognormal variable is positive)", ctx)
            d = LogNormal(path, mean, std, low, high)
            what = "lognormal"
        if low is not None or high is not None:
            mass = _normal_mass(*d._ab())  # of the normal of ln(x) for a lognormal
            if not mass >= 1e-6:
                raise _err(
                    file,
                    "low" if low is not None else "high",
                    spec.get("low", spec.get("high")),
                    f"a bound that keeps a real part of the {what}'s probability: [low, high] holds only "
                    f"{mass:.2g} of it; check mean, std, low and high",
                    ctx,
                )
        return d
    if kind == "choice":
        vals = spec["values"]
        if not isinstance(vals, list) or not vals:
            raise _err(file, "values", vals, "a non-empty list of values", ctx)
        keys = [_key(v) for v in vals]
        if len(set(keys)) != len(keys):
            raise _err(file, "values", vals, "distinct values (give a repeated value a larger weight instead)", ctx)
        if "weights" in spec:
            w = spec["weights"]
            if not isinstance(w, list):
                raise _err(file, "weights", w, f"a list of {len(vals)} numbers, one per value", ctx)
            weights = _probabilities(file, ctx, "weights", w, len(vals), normalise_counts=True)
        else:
            weights = tuple(1.0 / len(vals) for _ in vals)
        return Choice(path, tuple(vals), weights)
    if kind == "integers":
        low = _number(file, ctx, "low", spec["low"], integer=True)
        high = _number(file, ctx, "high", spec["high"], integer=True)
        if not low < high:
            raise _err(file, "high", spec["high"], f"> low = {low} (both ends are included)", ctx)
        return Integers(path, low, high)
    # empirical
    forms = [k for k in ("values", "edges", "file") if k in spec]
    if len(forms) != 1:
        raise _err(
            file,
            "empirical",
            {k: spec[k] for k in forms} or None,
            "exactly one of: 'values' with 'probabilities', 'edges' with 'probabilities', or 'file'",
            ctx,
        )
    form = forms[0]
    if form == "file":
        if "probabilities" in spec:
            raise _err(file, "probabilities", spec["probabilities"], "absent with 'file' (the CSV gives them)", ctx)
        base = Path(grid_dir) if grid_dir is not None else (Path(file).parent if file != "grid" else Path.cwd())
        return Empirical(path, **_read_histogram_csv(file, ctx, base, spec["file"]))
    if "probabilities" not in spec:
        raise _err(file, "probabilities", None, f"given with '{form}'", ctx)
    if form == "values":
        vals = spec["values"]
        if not isinstance(vals, list) or not vals:
            raise _err(file, "values", vals, "a non-empty list of numbers", ctx)
        vv = [_number(file, ctx, "values", v) for v in vals]
        vv = [int(v) if isinstance(orig, int) else v for v, orig in zip(vv, vals, strict=True)]
        if len(set(vv)) != len(vv):
            raise _err(file, "values", vals, "distinct values", ctx)
        p = _probabilities(file, ctx, "probabilities", spec["probabilities"], len(vals))
        return Empirical(path, values=tuple(vv), probabilities=p)
    edges = spec["edges"]
    if not isinstance(edges, list) or len(edges) < 2:
        raise _err(file, "edges", edges, "a list of at least 2 increasing bin edges", ctx)
    e = [_number(file, ctx, "edges", v) for v in edges]
    if any(b <= a for a, b in zip(e[:-1], e[1:], strict=True)):
        raise _err(file, "edges", edges, "strictly increasing", ctx)
    p = _probabilities(file, ctx, "probabilities", spec["probabilities"], len(e) - 1)
    return Empirical(path, lows=tuple(e[:-1]), highs=tuple(e[1:]), probabilities=p)


def _is_distribution(v: Mapping) -> bool:
    """A table with any non-table value is a distribution; one holding only tables is a
    namespace (TOML dotted or nested keys)."""
    return not all(isinstance(x, dict) for x in v.values())


def axis_entries(table: Mapping[str, Any]) -> list[tuple[str, Any]]:
    """The axis entries of a [random] table (its settings left out)."""
    return [(p, v) for p, v in flatten(table, _is_distribution) if p.split(".")[0] not in SETTINGS]


def _suggest_truncation(d: Distribution, r: Interval) -> str:
    if isinstance(d, (Normal, LogNormal)):
        lo, hi, lo_c, hi_c = d.support()
        parts = []
        if not r.lo_ok(lo, lo_c):
            x = float(_round_sig(np.array([d.mean - 4 * d.std]), 3)[0])
            if x > r.lo:
                parts.append(f"low = {_num(x)}")
            else:
                parts.append(f"low {'>' if r.lo_open else '>='} {_num(r.lo)}")
        if not r.hi_ok(hi, hi_c):
            x = float(_round_sig(np.array([d.mean + 4 * d.std]), 3)[0])
            if x < r.hi:
                parts.append(f"high = {_num(x)}")
            else:
                parts.append(f"high {'<' if r.hi_open else '<='} {_num(r.hi)}")
        return f": truncate it, e.g. with {' and '.join(parts)}"
    if isinstance(d, Uniform):
        return ": choose low and high within the allowed range"
    return ""


def _check_range(file: str, d: Distribution, r: Interval | frozenset) -> None:
    ctx = "[random]"
    if isinstance(r, frozenset):
        vals = d.values if isinstance(d, (Choice, Empirical)) and getattr(d, "values", None) is not None else None
        if vals is None:
            raise _err(
                file,
                d.path,
                d.text(),
                f"a 'choice' among the allowed values of {d.path} ({', '.join(sorted(map(str, r)))})",
                ctx,
            )
        bad = [v for v in vals if _key(v) not in r]
        if bad:
            raise _err(
                file, d.path, bad, f"among the allowed values of {d.path} ({', '.join(sorted(map(str, r)))})", ctx
            )
        return
    if r.integer and not d.integer_valued:
        raise _err(
            file,
            d.path,
            d.text(),
            f"an integer-valued distribution ('integers', or 'choice'/'empirical' of integers): {d.path} takes "
            + r.notation,
            ctx,
        )
    if isinstance(d, Choice):
        bad = [v for v in d.values if isinstance(v, bool) or not isinstance(v, (int, float)) or not r.contains(v)]
        if bad:
            raise _err(file, d.path, bad, f"values in {r.notation} (the allowed range of {d.path})", ctx)
        return
    lo, hi, lo_c, hi_c = d.support()
    if not r.covers(lo, hi, lo_c, hi_c):
        lb = "[" if lo_c else "("
        rb = "]" if hi_c else ")"
        msg = (
            f"The '{d.path}' distribution must stay within {r.notation}, the allowed range of {d.path}; "
            f"got {d.text()}, which takes values in {lb}{_num(lo)}, {_num(hi)}{rb}{_suggest_truncation(d, r)}."
        )
        raise _err(file, d.path, d.text(), r.notation, ctx, message=msg)


def parse_random(
    table: Mapping[str, Any],
    ranges: Mapping[str, Any] | None = None,
    *,
    file: str | Path = "grid",
    grid_dir: str | Path | None = None,
    require_known: bool = False,
) -> RandomSpec:
    """Validate a grid's ``[random]`` table; nothing is drawn.

    Parameters
    ----------
    table : mapping
        The table's contents as read from TOML (settings and axes; axes by quoted dotted
        paths or as nested tables).
    ranges : mapping, optional
        Dotted path -> what the input allows: an :class:`~bridgevib.errors.Interval`, a ``(lo, hi)`` tuple
        (closed ends, None for no bound) or a set/frozenset/list of allowed values.  A
        distribution that can leave its key's range is refused.
    file : str or Path
        The grid file, named in every message.
    grid_dir : str or Path, optional
        Folder against which an ``empirical`` ``file`` is resolved; default the grid
        file's folder.
    require_known : bool
        Refuse an axis whose path is not in ``ranges`` (it names no input).

    Returns
    -------
    RandomSpec

    Raises
    ------
    sweeps.GridError
        Naming the file, the key, its value and what is allowed.
    """
    file = str(file)
    if not isinstance(table, Mapping):
        raise _err(file, "random", table, "a table", None)
    ctx = "[random]"
    if "samples" not in table:
        raise _err(file, "samples", None, "given: the number of draws (an integer >= 1)", ctx)
    samples = table["samples"]
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise _err(file, "samples", samples, "an integer >= 1", ctx)
    if "seed" not in table:
        raise _err(file, "seed", None, "given: an integer >= 0 (the seed fixes the draws, and so the case ids)", ctx)
    seed = table["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise _err(file, "seed", seed, "an integer >= 0", ctx)
    method = table.get("method", "random")
    if method not in METHODS:
        raise _err(file, "method", method, "one of " + ", ".join(repr(m) for m in METHODS), ctx)
    crn = table.get("common_random_numbers", False)
    if not isinstance(crn, bool):
        raise _err(file, "common_random_numbers", crn, "true or false", ctx)
    if "block_size" in table:
        bs = table["block_size"]
        if method == "random":
            raise _err(file, "block_size", bs, "absent with method = 'random' (its blocks are fixed)", ctx)
        if isinstance(bs, bool) or not isinstance(bs, int) or not 2 <= bs <= _MAX_BLOCK:
            raise _err(file, "block_size", bs, f"an integer in [2, {_MAX_BLOCK}]", ctx)
        if method == "sobol" and bs & (bs - 1):
            raise _err(file, "block_size", bs, "a power of two for method = 'sobol' (a balanced Sobol' net)", ctx)
    else:
        bs = DEFAULT_BLOCK_SIZE
    target = table.get("target_ci_halfwidth")
    max_samples = table.get("max_samples")
    if target is not None:
        if isinstance(target, bool) or not isinstance(target, (int, float)) or not 0 < target < 0.5:
            raise _err(file, "target_ci_halfwidth", target, "a number in (0, 0.5)", ctx)
        if max_samples is None:
            raise _err(
                file,
                "max_samples",
                None,
                "given with target_ci_halfwidth (the most draws an adaptive run may make)",
                ctx,
            )
        target = float(target)
    if max_samples is not None:
        if target is None:
            raise _err(
                file, "max_samples", max_samples, "absent without target_ci_halfwidth (it bounds adaptive rounds)", ctx
            )
        if isinstance(max_samples, bool) or not isinstance(max_samples, int) or max_samples < samples:
            raise _err(file, "max_samples", max_samples, f"an integer >= samples = {samples}", ctx)
    entries = axis_entries(table)
    if not entries:
        raise _err(
            file, "random", dict(table), 'a table with at least one random axis ("path" = {distribution = ...})', None
        )
    rng_map = {p: _as_range(p, r) for p, r in (ranges or {}).items()}
    axes = []
    seen = set()
    for path, spec in entries:
        if path in seen:  # pragma: no cover - TOML refuses duplicate keys
            raise _err(file, path, spec, "given once", ctx)
        seen.add(path)
        if any(p == "" for p in path.split(".")):
            raise _err(file, path, spec, "a dotted path of case keys such as 'vehicle.speed_mph'", ctx)
        if not isinstance(spec, dict):
            raise _err(
                file,
                path,
                spec,
                "a setting ("
                + ", ".join(SETTINGS)
                + ") or a random axis: a dotted case path with a distribution table "
                'such as {distribution = "uniform", low = 0, high = 1}',
                ctx,
            )
        d = parse_distribution(path, spec, file=file, grid_dir=grid_dir)
        r = rng_map.get(path)
        if r is None and require_known:
            known = ", ".join(sorted(rng_map)) if rng_map else "none given"
            raise _err(file, path, spec, f"a path that names an input (known: {known})", ctx)
        if r is not None:
            _check_range(file, d, r)
        axes.append(d)
    if method == "sobol" and len(axes) > 21201:  # pragma: no cover - scipy's table
        raise _err(file, "method", method, "at most 21201 axes for 'sobol'", ctx)
    return RandomSpec(samples, seed, method, bs, crn, target, max_samples, tuple(axes), file)


# --------------------------------------------------------------------------- draws
def _words(s: str) -> tuple[int, int, int, int]:
    h = hashlib.sha256(s.encode()).digest()
    return tuple(int.from_bytes(h[4 * i : 4 * i + 4], "little") for i in range(4))


def _point_key(spec: RandomSpec, point: int | str | None) -> tuple[int, ...]:
    if spec.common_random_numbers or point is None:
        return (0, 0, 0, 0, 0)
    return (1, *_words(f"point:{point}"))


def _generator(spec: RandomSpec, pkey: tuple, block: int, extra: tuple = ()) -> np.random.Generator:
    ss = np.random.SeedSequence(spec.seed, spawn_key=(_METHOD_TAG[spec.method], *pkey, block, *extra))
    return np.random.Generator(np.random.PCG64(ss))


def _block(spec: RandomSpec, pkey: tuple, k: int) -> np.ndarray:
    B, d = spec.block_size, spec.dimension
    if spec.method == "random":
        out = np.empty((B, d))
        for j, a in enumerate(spec.axes):
            out[:, j] = _generator(spec, pkey, k, _words(f"axis:{a.path}")).random(B)
        return out
    from scipy.stats import qmc

    g = _generator(spec, pkey, k)
    if spec.method == "lhs":
        return qmc.LatinHypercube(d, scramble=True, rng=g).random(B)
    return qmc.Sobol(d, scramble=True, rng=g).random(B)


def _check_indices(start: Any, stop: Any) -> tuple[int, int]:
    from bridgevib.errors import InputError

    for name, v in (("start", start), ("stop", stop)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
            raise InputError(name, v, "an integer >= 0")
    if stop < start:
        raise InputError("stop", stop, f">= start = {start}")
    return int(start), int(stop)


def uniforms(spec: RandomSpec, start: int, stop: int, point: int | str | None = None) -> np.ndarray:
    """The design's uniforms in [0, 1) of samples ``start <= i < stop``.

    Parameters
    ----------
    spec : RandomSpec
    start, stop : int
        Sample indices (0-based, stop excluded).
    point : int or str, optional
        Stable key of the point of the other axes (ignored with common random numbers).

    Returns
    -------
    ndarray, shape (stop - start, spec.dimension)
        Column j belongs to ``spec.axes[j]``.
    """
    start, stop = _check_indices(start, stop)
    B = spec.block_size
    out = np.empty((stop - start, spec.dimension))
    pkey = _point_key(spec, point)
    i = start
    while i < stop:
        k = i // B
        j0 = i - k * B
        j1 = min(B, stop - k * B)
        out[i - start : i - start + (j1 - j0)] = _block(spec, pkey, k)[j0:j1]
        i += j1 - j0
    return out


def draw(spec: RandomSpec, start: int, stop: int, point: int | str | None = None) -> dict[str, np.ndarray]:
    """Values of every random axis for samples ``start <= i < stop``.

    Deterministic in ``spec.seed``; sample ``i`` is the same whatever ``start`` and ``stop``
    (a longer run extends a shorter one); costs O(stop - start + block_size).

    Returns
    -------
    dict
        Path -> array of ``stop - start`` values: float64 (continuous), int64
        (``integers``, integer values), or object (``choice`` of other values; shared
        objects: copy before changing them).  ``.tolist()`` gives Python values.
    """
    u = uniforms(spec, start, stop, point)
    return {a.path: a.ppf(u[:, j]) for j, a in enumerate(spec.axes)}


def sample(spec: RandomSpec, i: int, point: int | str | None = None) -> dict[str, Any]:
    """The values of sample ``i`` as Python objects (path -> value), ready to set in a case."""
    d = draw(spec, i, i + 1, point)
    return {p: copy.deepcopy(v.tolist()[0]) for p, v in d.items()}


# --------------------------------------------------------------------------- adaptive rounds
def binomial_interval(k: Any, n: Any, confidence: float = 0.95, method: str = "wilson"):
    """Confidence interval of a binomial proportion k/n.

    Parameters
    ----------
    k, n : int or array_like
        Exceedances and trials (0 <= k <= n, n >= 1).
    confidence : float, default 0.95
    method : {"wilson", "clopper-pearson"}
        Wilson score interval (default), or the exact Clopper-Pearson interval.

    Returns
    -------
    (low, high)
        Floats, or arrays of the broadcast shape.
    """
    from scipy import stats

    from bridgevib.errors import InputError

    if method not in _BINOMTEST_METHOD:
        raise InputError("method", method, "one of 'wilson', 'clopper-pearson'")
    if not 0 < confidence < 1:
        raise InputError("confidence", confidence, "in (0, 1)")
    kk, nn = np.broadcast_arrays(np.asarray(k, dtype=float), np.asarray(n, dtype=float))
    if np.any(nn < 1) or np.any(kk < 0) or np.any(kk > nn):
        raise InputError("k, n", (k, n), "0 <= k <= n and n >= 1")
    if np.any(kk != np.round(kk)) or np.any(nn != np.round(nn)):
        raise InputError("k, n", (k, n), "whole numbers")
    lo, hi = np.empty(kk.shape), np.empty(kk.shape)
    for i in np.ndindex(kk.shape):
        ci = stats.binomtest(int(kk[i]), int(nn[i])).proportion_ci(confidence, _BINOMTEST_METHOD[method])
        lo[i], hi[i] = ci.low, ci.high
    if lo.ndim == 0:
        return float(lo), float(hi)
    return lo, hi


#: scipy.stats.binomtest's name of each interval method
_BINOMTEST_METHOD = {"wilson": "wilson", "clopper-pearson": "exact"}


class AdaptiveStep(NamedTuple):
    """Outcome of :func:`next_total`: the total number of samples to reach next (None: stop),
    the widest 95 % half-width now and why."""

    next_total: int | None
    worst_halfwidth: float
    reason: str


def _needed_n(k: int, n: int, target: float) -> int:
    p = k / n if n else 0.5
    lo_n, hi_n = n, max(2 * n, 16)
    while True:
        lo, hi = binomial_interval(round(p * hi_n), hi_n)
        if (hi - lo) / 2 <= target or hi_n > 1e12:
            break
        hi_n *= 2
    while hi_n - lo_n > 1:
        mid = (lo_n + hi_n) // 2
        lo, hi = binomial_interval(round(p * mid), mid)
        if (hi - lo) / 2 <= target:
            hi_n = mid
        else:
            lo_n = mid
    return hi_n


def next_total(spec: RandomSpec, n_done: int, counts: Iterable[tuple[int, int]]) -> AdaptiveStep:
    """Next round of an adaptive run (``target_ci_halfwidth`` with ``max_samples``).

    Parameters
    ----------
    spec : RandomSpec
    n_done : int
        Samples drawn so far (per point).
    counts : iterable of (exceedances, n)
        One pair per exceedance probability that must reach the target (each criterion,
        location and group; see :func:`sweeps.assess.exceedance_counts`).

    Returns
    -------
    AdaptiveStep
        ``next_total`` None when every 95 % Wilson half-width is within the target or
        ``max_samples`` is reached.  Otherwise the total predicted to reach the target for
        the widest interval (holding its p), at least one more block and at most four times
        ``n_done``, rounded up to whole blocks for ``lhs``/``sobol``, capped at
        ``max_samples``.  The draws being fixed by the seed, the next round is samples
        ``n_done .. next_total``.
    """
    from bridgevib.errors import InputError

    if not spec.adaptive:
        raise InputError("spec", "target_ci_halfwidth = None", "an adaptive [random] table (target_ci_halfwidth)")
    target, cap = spec.target_ci_halfwidth, spec.max_samples
    worst, need = 0.0, 0
    counted = False
    for k, n in counts:
        counted = True
        if n == 0:
            worst, need = 1.0, max(need, 2 * max(n_done, 1))
            continue
        lo, hi = binomial_interval(k, n)
        h = (hi - lo) / 2
        worst = max(worst, h)
        if h > target:
            need = max(need, _needed_n(k, n, target))
    if not counted:
        raise InputError("counts", [], "at least one (exceedances, n) pair")
    if worst <= target:
        return AdaptiveStep(None, worst, f"every 95 % half-width <= {target:g}")
    if n_done >= cap:
        return AdaptiveStep(None, worst, f"max_samples = {cap} reached (widest half-width {worst:.4g} > {target:g})")
    B = spec.block_size
    step = B if spec.method != "random" else 1
    total = min(max(int(math.ceil(need * 1.05)), n_done + step), 4 * max(n_done, 1))
    if spec.method != "random":
        total = int(math.ceil(total / B) * B)
    total = min(total, cap)
    return AdaptiveStep(total, worst, f"widest 95 % half-width {worst:.4g} > {target:g}")
