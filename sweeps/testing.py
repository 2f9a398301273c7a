"""A tiny analytic stand-in engine, for testing the sweep machinery.

``build_case(d)`` accepts a case dict of the same shape as the real case files
(``engine = "toy"``, tables ``[bridge]``, ``[vehicle]``, ``[surface]``,
``[control]``), validates it strictly (unknown keys, wrong types and out-of-range
values raise :class:`bridgevib.errors.InputError` naming the key) and returns a
case whose ``run()`` gives a :class:`bridgevib.results.Result` computed from
closed-form histories, so that sweeps can be tested in milliseconds.  Its
``[control]`` table makes a case fail on purpose (``fail = "raise"``,
``"converge"``, ``"crash"``: the process exits at once with status 70, or ``"segfault"``: it
sends itself SIGSEGV) or take time
(``delay_s``), for the failure-isolation and kill/resume tests.  Use it with
``sweep run GRID --builder sweeps.testing:build_case``.
"""

from __future__ import annotations

import time

import numpy as np

from bridgevib.errors import ConvergenceError, InputError, check_int, check_nonnegative, check_positive
from bridgevib.results import Result
from bridgevib.units import FT, MPH

_ALLOWED = {
    "engine": None,
    "bridge": {"span_ft", "beams"},
    "vehicle": {"speed_mph", "weight_kips"},
    "surface": {"type", "waves_per_span", "amplitude_in"},
    "control": {"fail", "delay_s", "n_steps"},
}


class ToyCase:
    engine = "toy"

    def __init__(self, span_ft, beams, speed_mph, weight_kips, waves, amp_in, fail, delay_s, n_steps, surface_type):
        self.span_ft, self.beams, self.speed_mph = span_ft, beams, speed_mph
        self.weight_kips, self.waves, self.amp_in = weight_kips, waves, amp_in
        self.fail, self.delay_s, self.n_steps, self.surface_type = fail, delay_s, n_steps, surface_type

    def parameters(self) -> dict:
        return {
            "bridge_span_ft": self.span_ft,
            "bridge_beams": self.beams,
            "vehicle_speed_mph": self.speed_mph,
            "vehicle_weight_kips": self.weight_kips,
            "surface_type": self.surface_type,
            "surface_waves_per_span": self.waves,
            "surface_amplitude_in": self.amp_in,
            "control_fail": self.fail,
            "control_delay_s": self.delay_s,
            "solver_n_steps": self.n_steps,
        }

    def run(self, raise_on_failure: bool = True) -> Result:
        if self.delay_s:
            time.sleep(self.delay_s)
        if self.fail == "raise":
            raise RuntimeError("the toy engine was told to fail")
        if self.fail == "crash":
            import os

            os._exit(70)  # the interpreter dies, as on a segfault
        if self.fail == "segfault":
            import os
            import signal

            os.kill(os.getpid(), signal.SIGSEGV)  # a real segfault's signal
        if self.fail == "converge" and raise_on_failure:
            raise ConvergenceError("step 7 did not converge in 20 iterations")
        L = self.span_ft * FT
        v = self.speed_mph * MPH
        n = self.n_steps
        t = np.linspace(0.0, L / v, n + 1)
        x = v * t / L
        w = 2 * np.pi * 3.0
        labels = tuple(f"beam {j + 1}" for j in range(self.beams))
        acc = np.empty((n + 1, self.beams))
        dfl = np.empty((n + 1, self.beams))
        st = np.empty((n + 1, self.beams))
        for j in range(self.beams):
            share = (j + 1) / self.beams
            rough = 1.0 + self.amp_in * (1 + self.waves) * 0.3
            acc[:, j] = (self.speed_mph / 60.0) * share * rough * 2.0 * np.sin(w * t + 0.3 * j) * np.sin(np.pi * x)
            st[:, j] = self.weight_kips * 1e-4 * share * np.sin(np.pi * x)
            dfl[:, j] = st[:, j] * (1.0 + 0.05 * rough * np.abs(np.sin(w * t)))
        histories = {"acceleration": (labels, acc), "deflection": (labels, dfl), "static_deflection": (labels, st)}
        status = 1 if self.fail == "converge" else 0
        return Result(
            "toy",
            t,
            x,
            histories,
            {"n_steps": n},
            status,
            "did not converge" if status else "The crossing was integrated to the end.",
        )


def build_case(d: dict, where: str = "case") -> ToyCase:
    """Validate a toy case dict and return a :class:`ToyCase`."""
    if not isinstance(d, dict):
        raise InputError("case", d, "a table", where)
    for k, v in d.items():
        if k not in _ALLOWED:
            raise InputError(k, v, "a known table (" + ", ".join(_ALLOWED) + ")", where)
        if _ALLOWED[k] is not None:
            if not isinstance(v, dict):
                raise InputError(k, v, "a table", where)
            for kk in v:
                if kk not in _ALLOWED[k]:
                    raise InputError(
                        kk,
                        v[kk],
                        "a known key of [" + k + "] (" + ", ".join(sorted(_ALLOWED[k])) + ")",
                        f"{where} [{k}]",
                    )
    if d.get("engine", "toy") != "toy":
        raise InputError("engine", d.get("engine"), "'toy'", where)
    b, ve = d.get("bridge", {}), d.get("vehicle", {})
    s, c = d.get("surface", {}), d.get("control", {})
    span = check_positive("span_ft", b.get("span_ft", 60.0))
    beams = check_int("beams", b.get("beams", 3), lo=1, hi=10)
    speed = check_positive("speed_mph", ve.get("speed_mph", 60.0))
    weight = check_positive("weight_kips", ve.get("weight_kips", 72.0))
    stype = s.get("type", "level")
    if stype not in ("level", "half_sine"):
        raise InputError("type", stype, "one of 'level', 'half_sine'", f"{where} [surface]")
    waves = check_int("waves_per_span", s.get("waves_per_span", 0), lo=0, hi=100)
    amp = check_nonnegative("amplitude_in", s.get("amplitude_in", 0.0))
    if amp > 2.0:
        raise InputError("amplitude_in", amp, "in [0, 2]", f"{where} [surface]")
    fail = c.get("fail", "none")
    if fail not in ("none", "raise", "converge", "crash", "segfault"):
        raise InputError("fail", fail, "one of 'none', 'raise', 'converge', 'crash', 'segfault'", f"{where} [control]")
    delay = check_nonnegative("delay_s", c.get("delay_s", 0.0))
    n_steps = check_int("n_steps", c.get("n_steps", 200), lo=10, hi=100000)
    return ToyCase(
        float(span), beams, float(speed), float(weight), waves, float(amp), fail, float(delay), n_steps, stype
    )


# the protocol the sweep planner reads: the toy engine's tables are checked one by one
build_case.validate = build_case
build_case.independent_tables = ("bridge", "vehicle", "surface", "control")
