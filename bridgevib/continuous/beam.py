"""The continuous bridge of report section 2.3: a prismatic continuous beam with lumped
masses and viscous dashpots at the panel points (Figures 2.9 and 2.15).

A beam has any number of spans, each divided into equal panels (the report's n for the
side spans and m for the centre span).  The mass of each panel point is the beam's mass
over its tributary length (half a panel either side); masses at supports are dropped.
Dashpots are absolute, mass-proportional, c_r = 2 zeta omega_1 m_r, which gives the
damping ratio zeta (the report's c/c_r) in the lumped model's fundamental mode.

Coefficients (module :mod:`bridgevib.continuous._kernels.moment_distribution`, Numba):
effective stiffness and carry-over factors, moment-deflection coefficients J,
reaction-deflection coefficients R (eqs. 2-62 to 2-69), reaction-load coefficients Q for
a load anywhere in a panel, and angle coefficients theta_r (eq. 2-70).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

import numpy as np

from .._memo import Memo
from ..errors import InputError, Interval, check_positive
from ..sections import STEEL_MODULUS_PA
from ..sections import section as _section
from ..units import FT, IN, KIP, G
from ._kernels import moment_distribution as _md

__all__ = [
    "ContinuousBeam",
    "BeamSegment",
    "BeamCoefficients",
    "three_span_bpr",
    "SPAN_RATIO",
    "two_span_bpr",
    "BEAM_PRESETS",
    "beam_preset",
    "SLAB_I_IN4",
    "SLAB_WEIGHT_K_PER_FT",
]

#: Contribution of the 7.5 in deck to the total I of Tables 4.3 and 5.2: every row gives
#: I_total - 6 I_girder = 19 800 in^4 (e.g. 82 800 - 6 x 10 500).
SLAB_I_IN4 = 19800.0
#: Weight per foot of the 44 ft-roadway deck without girders: every row of Tables 4.3 and
#: 5.2 gives W_b - 6 w_girder = 4.75 k/ft (e.g. 5.77 - 6 x 0.170).
SLAB_WEIGHT_K_PER_FT = 4.75


@dataclass(frozen=True)
class BeamCoefficients:
    """Coefficients of the lumped beam model (SI). Node indices are panel points 0..N."""

    node_x_m: np.ndarray  # (N+1,) panel-point positions from the first abutment
    panel_lengths_m: np.ndarray  # (N+1,) h[r] = length of panel r (h[0] unused)
    free: np.ndarray  # indices of the deflecting nodes (not supports)
    supports: np.ndarray  # indices of the supports (abutments and piers)
    effective_stiffness_left: np.ndarray  # S_L[r], N m / rad
    effective_stiffness_right: np.ndarray  # S_R[r], N m / rad
    distribution_right: np.ndarray  # d_r
    carry_over_left: np.ndarray  # k'_{r,r-1} (clockwise convention, >= 0)
    carry_over_right: np.ndarray  # k'_{r-1,r}
    J: np.ndarray  # (N+1, N+1) bending moment at r per unit deflection at j, N m / m
    R: np.ndarray  # (N+1, N+1) upward reaction at r per unit deflection at j, N / m
    angle: np.ndarray  # theta_r, rad per N m (eq. 2-70)
    masses_kg: np.ndarray  # (n_free,)
    K: np.ndarray  # (n_free, n_free) stiffness = -R[free, free]

    @cached_property
    def free_then_supports(self) -> np.ndarray:
        """Node indices in the order of the results' locations: free nodes, then supports."""
        out = np.concatenate([self.free, self.supports])
        out.setflags(write=False)
        return out


@dataclass(frozen=True)
class BeamSegment:
    """A stretch of the beam whose section differs from its span's: a haunch, a cover plate
    (``[[bridge.segments]]``) or damage (``[[bridge.damage]]``, EI_factor in (0, 1]).

    Parameters
    ----------
    from_m, to_m : float
        Its ends, m from the first abutment (from_m < to_m).
    EI_N_m2 : float, optional
        Its flexural rigidity, N m^2 (a segment only; exclusive with ``EI_factor``).
    EI_factor : float, optional
        Its EI over the span's EI there (> 0).
    mass_factor : float
        Its mass per length over the span's there (> 0; 1: unchanged).
    """

    from_m: float
    to_m: float
    EI_N_m2: float | None = None
    EI_factor: float | None = None
    mass_factor: float = 1.0

    def __post_init__(self):
        check_positive("mass_factor", self.mass_factor)
        if (self.EI_N_m2 is None) == (self.EI_factor is None):
            raise InputError("EI_factor", self.EI_factor, "given, or EI_N_m2 (one of the two)")
        if self.EI_N_m2 is not None:
            check_positive("EI_N_m2", self.EI_N_m2)
        else:
            check_positive("EI_factor", self.EI_factor)
        if not (float(self.to_m) > float(self.from_m)):
            raise InputError("to_m", self.to_m, f"greater than from_m = {self.from_m:g} m")


def _per_span(name, value, n):
    """A float, or a tuple of ``n`` positive floats (one per span)."""
    if isinstance(value, (tuple, list, np.ndarray)):
        vals = tuple(float(v) for v in value)
        if len(vals) != n:
            raise InputError(name, tuple(value), f"one value, or a list of {n} (one per span)")
        for i, v in enumerate(vals):
            check_positive(f"{name}[{i}]", v)
        return vals
    check_positive(name, value)
    return value


@dataclass(frozen=True)
class ContinuousBeam:
    """A continuous beam with lumped masses (report section 2.3): prismatic on rigid supports
    as in the report, or with an EI and mass per span, segments, damage and elastic supports.

    Parameters
    ----------
    span_lengths_m : tuple of float
        Span lengths, m, from the first abutment (the report's aL, L, aL or L, L).
    panels_per_span : tuple of int
        Equal panels in each span (the report's n, m, n).
    EI_N_m2 : float or tuple of float
        Flexural rigidity of the whole cross section, N m^2 (the report's EI); or one per span.
    mass_per_length_kg_m : float or tuple of float
        Mass per length of the whole cross section, kg/m (the report's W_b / g); or one per span.
    damping_ratio : float
        Viscous damping as a fraction of critical in the lumped model's fundamental
        mode (the report's c/c_r), 0 <= zeta < 1.
    name : str
        Label.
    segments : tuple of BeamSegment
        Haunches, cover plates: stretches of another EI (and mass); they may not overlap.
    damage : tuple of BeamSegment
        Damaged stretches: EI_factor in (0, 1] times the EI there (a segment's included); they
        may not overlap one another.
    support_stiffness_N_m : tuple of float
        One vertical spring per support (abutments and piers, left to right), N/m; ``inf``
        for a rigid one; empty: every support rigid.

    Notes
    -----
    With scalar EI and mass, no segments, no damage and rigid supports (:attr:`is_prismatic`)
    the coefficients are those of the report's prismatic beam (the kernels in EI = 1 units);
    otherwise the members' kernels (:mod:`bridgevib.continuous._kernels.moment_distribution`,
    true units) build them from the panels' piecewise EI, and the elastic supports are
    condensed statically (docs/continuous_model.md, "Non-prismatic spans and elastic supports").
    """

    span_lengths_m: tuple
    panels_per_span: tuple
    EI_N_m2: float | tuple
    mass_per_length_kg_m: float | tuple
    damping_ratio: float = 0.02
    name: str = "continuous beam"
    segments: tuple = ()
    damage: tuple = ()
    support_stiffness_N_m: tuple = ()

    #: the bounds of the dimensionless inputs, once (the case table's keys read them)
    BOUNDS: ClassVar[dict[str, Interval]] = {
        "panels_per_span": Interval(1, 500, integer=True),
        "damping_ratio": Interval(0.0, 1.0, hi_open=True),
        "damage.EI_factor": Interval(0.0, 1.0, lo_open=True),
    }

    def __post_init__(self):
        spans = tuple(self.span_lengths_m)
        panels = tuple(self.panels_per_span)
        if len(spans) < 1:
            raise InputError("span_lengths_m", spans, "a list of at least one span length")
        for L in spans:
            check_positive("span_lengths_m", L)
        if len(panels) != len(spans):
            raise InputError("panels_per_span", panels, f"a list of {len(spans)} panel counts (one per span)")
        for n in panels:
            self.BOUNDS["panels_per_span"].check("panels_per_span", n)
        object.__setattr__(self, "EI_N_m2", _per_span("EI_N_m2", self.EI_N_m2, len(spans)))
        object.__setattr__(
            self, "mass_per_length_kg_m", _per_span("mass_per_length_kg_m", self.mass_per_length_kg_m, len(spans))
        )
        self.BOUNDS["damping_ratio"].check("damping_ratio", self.damping_ratio)
        if sum(panels) < 2:
            raise InputError("panels_per_span", panels, "at least 2 panels in all (one deflecting node)")
        object.__setattr__(self, "span_lengths_m", tuple(float(L) for L in spans))
        object.__setattr__(self, "panels_per_span", tuple(int(n) for n in panels))
        Lb = float(sum(self.span_lengths_m))
        for what in ("segments", "damage"):
            items = tuple(getattr(self, what))
            object.__setattr__(self, what, items)
            order = sorted(range(len(items)), key=lambda i: items[i].from_m)
            for i in order:
                sg = items[i]
                if not isinstance(sg, BeamSegment):
                    raise InputError(f"{what}[{i}]", sg, "a BeamSegment")
                if sg.from_m < 0.0:
                    raise InputError(f"{what}[{i}].from_m", sg.from_m, "0 or more (m from the first abutment)")
                if sg.to_m > Lb * (1.0 + 1e-12):
                    raise InputError(f"{what}[{i}].to_m", sg.to_m, f"at most the bridge's length {Lb:g} m")
                if what == "damage":
                    factor = self.BOUNDS["damage.EI_factor"]
                    if sg.EI_factor is None or not factor.contains(sg.EI_factor):
                        raise InputError(f"{what}[{i}].EI_factor", sg.EI_factor, factor.allowed)
                    if sg.mass_factor != 1.0:
                        raise InputError(f"{what}[{i}].mass_factor", sg.mass_factor, "1 (damage changes EI only)")
            for i, j in zip(order, order[1:], strict=False):
                if items[j].from_m < items[i].to_m:
                    raise InputError(
                        f"{what}[{j}].from_m",
                        items[j].from_m,
                        f"at least {items[i].to_m:g} m, the end of {what}[{i}] (they may not overlap)",
                    )
        ks = tuple(float(k) for k in self.support_stiffness_N_m)
        if ks:
            n_sup = len(spans) + 1
            if len(ks) != n_sup:
                raise InputError(
                    "support_stiffness_N_m", ks, f"a list of {n_sup} stiffnesses (one per support, inf: rigid)"
                )
            for i, k in enumerate(ks):
                if not (k > 0.0):
                    raise InputError(f"support_stiffness_N_m[{i}]", k, '> 0 ("inf" for a rigid support)')
            if all(np.isinf(k) for k in ks):
                ks = ()
        object.__setattr__(self, "support_stiffness_N_m", ks)

    @property
    def is_prismatic(self) -> bool:
        """The report's beam: one EI and mass, no segments or damage, rigid supports (the
        coefficients of the prismatic kernels, bit for bit as they always were)."""
        return (
            not isinstance(self.EI_N_m2, tuple)
            and not isinstance(self.mass_per_length_kg_m, tuple)
            and not self.segments
            and not self.damage
            and not self.support_stiffness_N_m
        )

    # ----------------------------------------------------------------- geometry
    @property
    def length_m(self) -> float:
        """Total bridge length L_b, m."""
        return float(sum(self.span_lengths_m))

    @cached_property
    def node_x_m(self) -> np.ndarray:
        xs = [0.0]
        x0 = 0.0
        for L, n in zip(self.span_lengths_m, self.panels_per_span, strict=True):
            xs.extend(x0 + L * np.arange(1, n + 1) / n)
            x0 += L
        return np.array(xs)

    @cached_property
    def support_nodes(self) -> np.ndarray:
        return np.concatenate([[0], np.cumsum(self.panels_per_span)]).astype(np.int64)

    @cached_property
    def free_nodes(self) -> np.ndarray:
        N = sum(self.panels_per_span)
        return np.setdiff1d(np.arange(N + 1), self.support_nodes).astype(np.int64)

    @cached_property
    def node_labels(self) -> tuple:
        """'node 1' ... numbered like the report (deflecting nodes only, left to right)."""
        return tuple(f"node {k + 1}" for k in range(self.free_nodes.size))

    @cached_property
    def support_labels(self) -> tuple:
        return tuple(f"support {k + 1}" for k in range(self.support_nodes.size))

    def describe_position(self, x_m: float) -> tuple[int | None, str]:
        """Span number (1 = leftmost; None at a support) and a readable label of a position
        ``x_m`` from the left end: "span 2 midspan", "span 1 at 0.25 of the span", "pier 1",
        "left abutment"."""
        ends = np.concatenate([[0.0], np.cumsum(self.span_lengths_m)])
        tol = 1e-9 * self.length_m
        for k, e in enumerate(ends):
            if abs(x_m - e) <= tol:
                if k == 0:
                    return None, "left abutment"
                if k == ends.size - 1:
                    return None, "right abutment"
                return None, f"pier {k}"
        span = int(np.clip(np.searchsorted(ends, x_m, side="right"), 1, ends.size - 1))
        f = (x_m - ends[span - 1]) / self.span_lengths_m[span - 1]
        if abs(f - 0.5) <= 1e-9:
            return span, f"span {span} midspan"
        return span, f"span {span} at {f:.3g} of the span"

    def location_info(self, sections_x_over_Lb=()) -> dict[str, dict]:
        """Where every output location is: ``label -> {location_x_m, location_x_over_Lb,
        location_span, location_label}`` for the nodes ("node 1"...), the supports
        ("support 1"...) and the sections ``"section x/L_b=<s>"`` of ``sections_x_over_Lb``;
        x from the left end, m; span numbered from 1 (None at a support)."""
        Lb = self.length_m
        out: dict[str, dict] = {}
        x = self.node_x_m
        places = [(lab, float(x[i])) for lab, i in zip(self.node_labels, self.free_nodes, strict=True)]
        places += [(lab, float(x[i])) for lab, i in zip(self.support_labels, self.support_nodes, strict=True)]
        places += [(f"section x/L_b={s:g}", float(s) * Lb) for s in sections_x_over_Lb]
        for lab, xm in places:
            span, text = self.describe_position(xm)
            out[lab] = {
                "location_x_m": xm,
                "location_x_over_Lb": xm / Lb,
                "location_span": span,
                "location_label": text,
            }
        return out

    # ------------------------------------------------------------- coefficients
    @cached_property
    def coefficients(self) -> BeamCoefficients:
        if not self.is_prismatic:
            return self._member_coefficients
        x = self.node_x_m
        N = x.size - 1
        h = np.empty(N + 1)
        h[0] = 0.0
        h[1:] = np.diff(x)
        S_L = np.empty(N + 1)
        S_R = np.empty(N + 1)
        d = np.empty(N + 1)
        cL = np.empty(N + 1)
        cR = np.empty(N + 1)
        _md.effective_coefficients(h, S_L, S_R, d, cL, cR)
        J = np.zeros((N + 1, N + 1))
        _md.moment_deflection_coefficients(h, d, cL, cR, J)
        R = np.zeros((N + 1, N + 1))
        _md.reaction_deflection_coefficients(h, J, R)
        EI = self.EI_N_m2
        with np.errstate(divide="ignore"):
            angle = np.where(S_L > 0, 1.0 / np.where(S_L > 0, S_L, 1), 0.0) + np.where(
                S_R > 0, 1.0 / np.where(S_R > 0, S_R, 1), 0.0
            )
        free = self.free_nodes
        trib = np.zeros(N + 1)
        trib[1:] += h[1:] / 2.0
        trib[:-1] += h[1:] / 2.0
        masses = self.mass_per_length_kg_m * trib[free]
        K = -EI * R[np.ix_(free, free)]
        return BeamCoefficients(
            x, h, free, self.support_nodes, EI * S_L, EI * S_R, d, cL, cR, EI * J, EI * R, angle / EI, masses, K
        )

    @cached_property
    def panel_responses(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(GA, GB, QA, QB): nodal moments and reactions of the held beam (EI = 1) for a unit
        fixed-end moment at the left (A) or right (B) end of each panel, distributed
        (:func:`bridgevib.continuous._kernels.moment_distribution.panel_end_moment_responses`)."""
        c = self.coefficients
        N = c.node_x_m.size - 1
        out = _md.PanelResponses(*(np.zeros((N + 1, N + 1)) for _ in range(4)))
        _md.panel_end_moment_responses(
            c.panel_lengths_m, c.distribution_right, c.carry_over_left, c.carry_over_right, *out
        )
        return out

    @cached_property
    def stiffness_inverse(self) -> np.ndarray:
        """K^-1 of the free nodes, m/N: the static deflections per unit nodal force."""
        return np.linalg.inv(self.coefficients.K)

    def _basis(self, B):
        GA, GB, QA, QB = self.panel_responses
        if not self.is_prismatic:
            # the supports' rows of B: their deflections per coordinate (elastic supports);
            # J B in true units, as the members' kernel takes it
            B = self.support_transform @ B[self.free_nodes]
            return _md.Basis(B, QA @ B, QB @ B, self.held_moments @ B)
        J1 = self.coefficients.J / self.EI_N_m2
        return _md.Basis(B, QA @ B, QB @ B, J1 @ B)

    @cached_property
    def nodal_basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(B, QA B, QB B, J B) with B (N+1, n) selecting the free nodes (EI = 1 units):
        the inputs of :func:`bridgevib.continuous._kernels.moment_distribution.crossing_axle_coefficients`
        for nodal coordinates."""
        c = self.coefficients
        B = np.zeros((c.node_x_m.size, c.free.size))
        B[c.free, np.arange(c.free.size)] = 1.0
        return self._basis(B)

    @cached_property
    def modal_basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The same as :attr:`nodal_basis` with B = the mass-normalised modes (zero at the
        supports)."""
        c = self.coefficients
        B = np.zeros((c.node_x_m.size, c.free.size))
        B[c.free] = self.modes[1]
        return self._basis(B)

    # ------------------------------------------------- non-prismatic members, springs
    def EI_pieces(self) -> tuple[np.ndarray, np.ndarray]:
        """(breaks (k+1,), EI (k,)): the beam's EI, N m^2, piecewise constant between the breaks
        (m from the first abutment): the span's, a segment's in its stretch (its EI, or its
        factor times the span's), times a damage's factor in its stretch."""
        ends = np.concatenate([[0.0], np.cumsum(self.span_lengths_m)])
        Lb = ends[-1]
        pts = [ends, self.node_x_m]
        for sg in self.segments + self.damage:
            pts.append(np.array([sg.from_m, min(sg.to_m, Lb)]))
        br = np.unique(np.concatenate(pts))
        # a break within round-off of a panel point is that panel point (no sliver pieces)
        x = self.node_x_m
        near = np.clip(np.searchsorted(x, br), 1, x.size - 1)
        for k, b in enumerate(br):
            for j in (near[k] - 1, near[k]):
                if abs(b - x[j]) <= 1e-9 * Lb:
                    br[k] = x[j]
        br = np.unique(br)
        mid = 0.5 * (br[:-1] + br[1:])
        span = np.clip(np.searchsorted(ends, mid, side="right") - 1, 0, len(self.span_lengths_m) - 1)
        EI_span = np.broadcast_to(np.asarray(self.EI_N_m2, dtype=float), (len(self.span_lengths_m),))
        EI = EI_span[span].copy()
        for sg in self.segments:
            inside = (mid > sg.from_m) & (mid < sg.to_m)
            EI[inside] = sg.EI_N_m2 if sg.EI_N_m2 is not None else sg.EI_factor * EI[inside]
        for sg in self.damage:
            inside = (mid > sg.from_m) & (mid < sg.to_m)
            EI[inside] *= sg.EI_factor
        return br, EI

    def mass_pieces(self) -> tuple[np.ndarray, np.ndarray]:
        """(breaks, mass per length kg/m between them): the span's times a segment's mass_factor."""
        ends = np.concatenate([[0.0], np.cumsum(self.span_lengths_m)])
        pts = [ends] + [np.array([sg.from_m, min(sg.to_m, ends[-1])]) for sg in self.segments]
        br = np.unique(np.concatenate(pts))
        mid = 0.5 * (br[:-1] + br[1:])
        span = np.clip(np.searchsorted(ends, mid, side="right") - 1, 0, len(self.span_lengths_m) - 1)
        m_span = np.broadcast_to(np.asarray(self.mass_per_length_kg_m, dtype=float), (len(self.span_lengths_m),))
        m = m_span[span].copy()
        for sg in self.segments:
            m[(mid > sg.from_m) & (mid < sg.to_m)] *= sg.mass_factor
        return br, m

    @property
    def total_mass_kg(self) -> float:
        """The beam's mass, kg (the mass per length integrated over the bridge)."""
        if not isinstance(self.mass_per_length_kg_m, tuple) and not self.segments:
            return self.mass_per_length_kg_m * self.length_m
        br, m = self.mass_pieces()
        return float(np.sum(m * np.diff(br)))

    @cached_property
    def members(self) -> _md.Members:
        """The panels as members of piecewise EI (:class:`.._kernels.moment_distribution.Members`)."""
        x = self.node_x_m
        N = x.size - 1
        br, EI = self.EI_pieces()
        start = br[:-1]
        panel = np.clip(np.searchsorted(x, 0.5 * (br[:-1] + br[1:])), 1, N)
        x0s, x1s, inv, ptr = [], [], [], np.zeros(N + 2, dtype=np.int64)
        for p in range(1, N + 1):
            ptr[p] = len(x0s)
            for k in np.flatnonzero(panel == p):
                lo, hi, w = start[k] - x[p - 1], br[k + 1] - x[p - 1], 1.0 / EI[k]
                if len(x0s) > ptr[p] and inv[-1] == w:
                    x1s[-1] = hi  # the same EI as the piece before it in this panel: one piece
                else:
                    x0s.append(lo)
                    x1s.append(hi)
                    inv.append(w)
            x0s[ptr[p]] = 0.0  # the panel's pieces span it exactly
            x1s[-1] = x[p] - x[p - 1]
        ptr[N + 1] = len(x0s)
        F = [np.zeros(N + 1) for _ in range(3)]
        h = np.concatenate([[0.0], np.diff(x)])
        a0, a1, ai = np.array(x0s), np.array(x1s), np.array(inv)
        _md.member_flexibilities(h, ptr, a0, a1, ai, *F)
        return _md.Members(ptr, a0, a1, ai, *F)

    @cached_property
    def _member_arrays(self):
        """(h, S_L, S_R, d, cof_L, cof_R, J, R) of the members' kernels, true units, every
        column of J and R (a support that deflects included)."""
        x = self.node_x_m
        N = x.size - 1
        h = np.concatenate([[0.0], np.diff(x)])
        mb = self.members
        kAA, kAB, kBB, S_L, S_R, d, cL, cR = (np.empty(N + 1) for _ in range(8))
        _md.member_effective_coefficients(mb.F11, mb.F12, mb.F22, kAA, kAB, kBB, S_L, S_R, d, cL, cR)
        J = np.zeros((N + 1, N + 1))
        _md.member_moment_deflection_coefficients(h, kAA, kAB, kBB, d, cL, cR, J)
        R = np.zeros((N + 1, N + 1))
        _md.reaction_deflection_coefficients(h, J, R)
        return h, S_L, S_R, d, cL, cR, J, R

    @property
    def held_moments(self) -> np.ndarray:
        """J (N+1, N+1): nodal moments, N m, per unit deflection of any panel point, m (the
        members' kernel; the supports' columns too)."""
        return self._member_arrays[6]

    @cached_property
    def soft_supports(self) -> np.ndarray:
        """Indices (into the panel points) of the supports on finite springs."""
        ks = np.array(self.support_stiffness_N_m, dtype=float)
        if ks.size == 0:
            return np.zeros(0, dtype=np.int64)
        return self.support_nodes[np.isfinite(ks)]

    @cached_property
    def _condensation(self):
        """(C, T): C = (diag(k) - R_ss)^-1 over the soft supports s, and T (N+1, n_free) the
        deflections of every panel point per unit deflection of each free node with the soft
        supports in equilibrium, y_s = C (R_sf y_f + Q_s P)."""
        R = self._member_arrays[7]
        s, f = self.soft_supports, self.free_nodes
        ks = np.array(self.support_stiffness_N_m, dtype=float)
        k_soft = ks[np.isfinite(ks)] if ks.size else np.zeros(0)
        C = np.linalg.inv(np.diag(k_soft) - R[np.ix_(s, s)]) if s.size else np.zeros((0, 0))
        T = np.zeros((self.node_x_m.size, f.size))
        T[f, np.arange(f.size)] = 1.0
        if s.size:
            T[s] = C @ R[np.ix_(s, f)]
        return C, T

    @property
    def support_transform(self) -> np.ndarray:
        """T (N+1, n_free): every panel point's deflection per unit deflection of each free node
        (rows 1 at the free nodes; the soft supports' C R_sf; 0 at the rigid supports)."""
        return self._condensation[1]

    @cached_property
    def _member_coefficients(self) -> BeamCoefficients:
        x = self.node_x_m
        h, S_L, S_R, d, cL, cR, J, R = self._member_arrays
        f, s = self.free_nodes, self.soft_supports
        C, T = self._condensation
        K = -(R[np.ix_(f, f)] + (R[np.ix_(f, s)] @ C @ R[np.ix_(s, f)] if s.size else 0.0))
        # the moments and reactions per unit free-node deflection with the soft supports in
        # equilibrium (the columns the statics read; the others as held)
        Je, Re = J.copy(), R.copy()
        Je[:, f] = J @ T
        Re[:, f] = R @ T
        with np.errstate(divide="ignore"):
            angle = np.where(S_L > 0, 1.0 / np.where(S_L > 0, S_L, 1), 0.0) + np.where(
                S_R > 0, 1.0 / np.where(S_R > 0, S_R, 1), 0.0
            )
        # lumped masses: the mass per length integrated over each panel point's tributary
        # length (half a panel either side)
        br, m = self.mass_pieces()
        cum = np.concatenate([[0.0], np.cumsum(m * np.diff(br))])

        def mass_to(xq):
            k = np.clip(np.searchsorted(br, xq, side="right") - 1, 0, m.size - 1)
            return cum[k] + m[k] * (xq - br[k])

        lo = np.concatenate([[x[0]], 0.5 * (x[:-1] + x[1:])])
        hi = np.concatenate([0.5 * (x[:-1] + x[1:]), [x[-1]]])
        masses = (mass_to(hi) - mass_to(lo))[f]
        return BeamCoefficients(x, h, f, self.support_nodes, S_L, S_R, d, cL, cR, Je, Re, angle, masses, K)

    def load_transfer(self, Q: np.ndarray, G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The held beam's reactions Q and moments G (S, N+1, na) per unit axle load with the
        soft supports in equilibrium: Q + R_:s C Q_s and G + J_:s C Q_s (the free nodes' loads,
        the supports' reactions, the moments with every free node held); unchanged without
        springs."""
        s = self.soft_supports
        if not s.size:
            return Q, G
        J, R = self._member_arrays[6], self._member_arrays[7]
        C, _ = self._condensation
        CQ = C @ Q[:, s, :]  # (S, n_soft, na)
        return Q + R[:, s] @ CQ, G + J[:, s] @ CQ

    def support_deflections_m(self, reactions_N: np.ndarray) -> np.ndarray:
        """Every support's deflection (S, n_sup), m, downward: its reaction over its spring
        (0 for a rigid support)."""
        ks = np.array(self.support_stiffness_N_m, dtype=float)
        if ks.size == 0:
            return np.zeros_like(reactions_N)
        return reactions_N / ks[None, :]

    def member_axle_coefficients(self, axle_x: np.ndarray, modal: bool, couple_nodes: bool) -> _md.AxleCoefficients:
        """The axles' coefficients of a crossing for the members' kernel (true units: Hpp in
        m/N), Q and G with the soft supports in equilibrium (:meth:`load_transfer`), and Hpp
        with the soft supports' settlement under the held beam's reactions, H_s C Q_s."""
        co = self.coefficients
        S, n_ax = axle_x.shape
        Nn = co.node_x_m.size - 1
        basis = self.modal_basis if modal else self.nodal_basis
        s = self.soft_supports
        nb = basis.B.shape[1]
        if s.size:  # the soft supports' unit deflections as extra columns: their H_s and Q_s
            E = np.zeros((Nn + 1, s.size))
            E[s, np.arange(s.size)] = 1.0
            GA, GB, QA, QB = self.panel_responses
            J = self.held_moments
            basis = _md.Basis(*(np.hstack([b, e]) for b, e in zip(basis, (E, QA @ E, QB @ E, J @ E), strict=True)))
        nt = basis.B.shape[1]
        out = _md.AxleCoefficients(
            Q=np.zeros((S, Nn + 1, n_ax)),
            G=np.zeros((S, Nn + 1, n_ax)),
            QfB=np.zeros((S, nt, n_ax)),
            HyB=np.zeros((S, n_ax, nt)),
            Hpp=np.zeros((S, n_ax, n_ax)),
        )
        _md.crossing_axle_coefficients_members(
            _md.Panels(co.panel_lengths_m, co.node_x_m),
            self.members,
            self.panel_responses,
            basis,
            axle_x,
            couple_nodes,
            out,
        )
        if not s.size:
            return out
        C, _ = self._condensation
        Hpp = out.Hpp + (out.HyB[:, :, nb:] @ C) @ out.QfB[:, nb:, :]
        Q, G = self.load_transfer(out.Q, out.G)
        return _md.AxleCoefficients(
            Q=Q,
            G=G,
            QfB=np.ascontiguousarray(out.QfB[:, :nb, :]),
            HyB=np.ascontiguousarray(out.HyB[:, :, :nb]),
            Hpp=Hpp,
        )

    # -------------------------------------------------------------------- modes
    @cached_property
    def modes(self) -> tuple[np.ndarray, np.ndarray]:
        """Natural frequencies (Hz, ascending) and mass-normalised mode shapes (columns)."""
        c = self.coefficients
        m = c.masses_kg
        Minv_half = 1.0 / np.sqrt(m)
        A = Minv_half[:, None] * c.K * Minv_half[None, :]
        w2, V = np.linalg.eigh(0.5 * (A + A.T))
        w2 = np.clip(w2, 0.0, None)
        return np.sqrt(w2) / (2.0 * np.pi), Minv_half[:, None] * V

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.modes[0]

    @property
    def fundamental_frequency_hz(self) -> float:
        return float(self.modes[0][0])

    @property
    def dashpots_N_s_m(self) -> np.ndarray:
        """Nodal dashpot coefficients c_r = 2 zeta omega_1 m_r, N s/m."""
        w1 = 2.0 * np.pi * self.fundamental_frequency_hz
        return 2.0 * self.damping_ratio * w1 * self.coefficients.masses_kg

    # ------------------------------------------------------------------ statics
    def load_coefficients(self, x_m):
        """Reactions Q (N+1,) and nodal moments G (N+1,) for a unit load at ``x_m``
        with every panel point held against deflection (G in N m per N)."""
        c = self.coefficients
        N = c.node_x_m.size - 1
        if not self.is_prismatic:
            out = self.member_axle_coefficients(np.array([[float(x_m)]]), False, False)
            return out.Q[0, :, 0].copy(), out.G[0, :, 0].copy()
        Q = np.zeros(N + 1)
        Gm = np.zeros(N + 1)
        x = float(x_m)
        if 0.0 < x < c.node_x_m[-1]:  # off the bridge: no load on it
            p = int(np.clip(np.searchsorted(c.node_x_m, x, side="left"), 1, N))
            _md.unit_load_coefficients(
                c.panel_lengths_m,
                c.distribution_right,
                c.carry_over_left,
                c.carry_over_right,
                p,
                x - c.node_x_m[p - 1],
                Gm,
                Q,
            )
        return Q, Gm


_SHARED = Memo(max_kept=32)


def shared_beam(beam: ContinuousBeam) -> ContinuousBeam:
    """The equal beam built earlier in this process, if any, else ``beam`` itself.

    A beam's coefficients, modes and load responses are cached on the instance; a sweep
    builds one beam per case, mostly equal ones, so the case builders pass them through
    here and the coefficients are computed once per distinct beam and process (the last 32
    distinct beams are kept).
    """
    return _SHARED.get(beam, lambda: beam)


# ----------------------------------------------------------------------- presets
_TABLE_43 = {  # three-span B.P.R. bridges, 44 ft roadway, spans 4:5:4 (Table 4.3)
    (40, 50, 40): "30WF99",
    (48, 60, 48): "33WF118",
    (56, 70, 56): "36WF150",
    (64, 80, 64): "36WF170",
    (72, 90, 72): "36WF230",
    (80, 100, 80): "36WF245",
}
_TABLE_52 = {60: "33WF118", 80: "36WF170", 100: "36WF245"}  # two-span (Table 5.2)


def bpr_section_properties(girder: str, n_girders: int = 6):
    """I (in^4) and W_b (k/ft) of a B.P.R. 44 ft-roadway cross section with ``n_girders``
    girders: n I_girder + 19 800 in^4 and n w_girder + 4.75 k/ft for the six of Tables 4.3 and
    5.2, the deck's share scaled by n / 6 for other counts."""
    s = _section(girder)
    I_total_in4 = n_girders * s.I_in4 + SLAB_I_IN4 * n_girders / 6.0
    W_b_k_ft = n_girders * s.weight_k_per_ft + SLAB_WEIGHT_K_PER_FT * n_girders / 6.0
    return I_total_in4, W_b_k_ft


def bpr_beam(spans_ft, panels, girder: str, damping_ratio: float = 0.02, name: str | None = None):
    """A 44 ft-roadway B.P.R. bridge idealised as one beam: six ``girder`` sections and the
    7.5 in deck; I = 6 I_girder + 19 800 in^4, W_b = 6 w_girder + 4.75 k/ft, E = 29 000 ksi."""
    I_in4, W = bpr_section_properties(girder)
    return ContinuousBeam(
        tuple(L * FT for L in spans_ft),
        tuple(panels),
        STEEL_MODULUS_PA * I_in4 * IN**4,
        W * KIP / FT / G,
        damping_ratio,
        name or f"{'-'.join(f'{s:g}' for s in spans_ft)} ft {girder}",
    )


#: the side span over the centre span a of a three-span bridge (the case table's span_ratio reads it)
SPAN_RATIO = Interval(0.0, 10.0, lo_open=True)


def three_span_bpr(
    center_span_ft: float = 80.0,
    span_ratio: float = 0.8,
    girder: str | None = None,
    n: int = 4,
    m: int = 4,
    damping_ratio: float = 0.02,
) -> ContinuousBeam:
    """The report's three-span bridge: side spans a L, centre span L (Chapter IV).

    With the default 4:5:4 ratio the girder defaults to Table 4.3's section for that span.
    """
    check_positive("center_span_ft", center_span_ft)
    SPAN_RATIO.check("span_ratio", span_ratio)
    side = span_ratio * center_span_ft
    if girder is None:
        key = (round(side), round(center_span_ft), round(side))
        if key not in _TABLE_43:
            raise InputError(
                "girder",
                None,
                "given for spans other than Table 4.3's " + ", ".join("-".join(map(str, k)) for k in _TABLE_43),
            )
        girder = _TABLE_43[key]
    return bpr_beam((side, center_span_ft, side), (n, m, n), girder, damping_ratio)


def two_span_bpr(
    span_ft: float = 60.0, girder: str | None = None, n: int = 4, damping_ratio: float = 0.02
) -> ContinuousBeam:
    """The report's two-span bridge of equal spans (Chapter V)."""
    check_positive("span_ft", span_ft)
    if girder is None:
        if round(span_ft) not in _TABLE_52:
            raise InputError("girder", None, "given for spans other than Table 5.2's 60, 80, 100 ft")
        girder = _TABLE_52[round(span_ft)]
    return bpr_beam((span_ft, span_ft), (n, n), girder, damping_ratio)


BEAM_PRESETS = {f"three-span {k[0]}-{k[1]}-{k[2]}": (lambda k=k: three_span_bpr(k[1], k[0] / k[1])) for k in _TABLE_43}
BEAM_PRESETS.update({f"two-span {L}-{L}": (lambda L=L: two_span_bpr(L)) for L in _TABLE_52})


def beam_preset(name: str) -> ContinuousBeam:
    """A named preset: 'three-span 64-80-64', 'two-span 60-60', ..."""
    if name not in BEAM_PRESETS:
        raise InputError("preset", name, "one of " + ", ".join(repr(k) for k in BEAM_PRESETS))
    return BEAM_PRESETS[name]()
