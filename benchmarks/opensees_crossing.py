"""Optional side-by-side benchmark: the continuous engine against OpenSeesPy.

A linear moving-force crossing of a continuous beam is integrated in OpenSeesPy with a
model built to match ours node for node: a 2-D line of ``elasticBeamColumn`` elements
(``panels[i]`` per span, so the nodes sit at our panel points), pinned supports at every
span end, lumped translational masses ``mass_kg_m`` times the tributary length at the
nodes (none at the supports), massless rotations, mass-proportional Rayleigh damping
giving ``damping_ratio`` in the fundamental mode, and Newmark's linear-acceleration method
(gamma = 1/2, beta = 1/6).  The moving forces reach the nodes as consistent (Hermite
cubic) equivalent nodal forces and moments of the element that holds them; with the
rotations massless and condensed statically this is exactly our held-beam nodal
reactions, so the two engines solve the same discrete equations.

OpenSeesPy is never required.  Its Linux wheel (``openseespylinux``) imports only with
its bundled ``lib`` folder on ``LD_LIBRARY_PATH``, which must be set before a process
starts; every OpenSees run therefore happens in a child process (this file run with
``--child``) that reads its inputs as JSON on stdin and writes its results as JSON on
stdout.

    python benchmarks/opensees_crossing.py    # compare on the three-span 64-80-64 bridge

Set ``BRIDGEVIB_NO_OPENSEES=1`` to make :func:`available` report False.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import subprocess
import sys
import time
from functools import lru_cache
from pathlib import Path

import numpy as np

__all__ = ["available", "library_path", "run", "main"]

#: Setting this environment variable to a non-empty value other than "0" disables OpenSees.
DISABLE_ENV = "BRIDGEVIB_NO_OPENSEES"

_PROBE_TIMEOUT_S = 120.0
#: Steps between resets of the rotations' velocities and accelerations to zero.  On a
#: massless, undamped DOF the linear-acceleration recursion of velocity and acceleration
#: has the spurious root -(2 + sqrt 3), so they grow by 3.73 a step and overflow to NaN
#: after some 540 steps.  They enter no equation (their rows of M and C are zero), so
#: resetting them changes nothing else; every 100 steps they stay below 1e60.  A reset
#: costs a ``domainChange`` (the integrator keeps its own copy of the response).
_ROTATION_RESET_STEPS = 100


def library_path() -> str | None:
    """The shared-library folder bundled with the installed OpenSeesPy Linux wheel.

    Found from the import system's metadata (``importlib.util.find_spec``) without
    importing the package.

    Returns
    -------
    str or None
        Absolute path of ``openseespylinux/lib``, or None when that distribution is not
        installed or has no such folder.
    """
    try:
        spec = importlib.util.find_spec("openseespylinux")
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    lib = Path(next(iter(spec.submodule_search_locations))) / "lib"
    return str(lib.resolve()) if lib.is_dir() else None


def _child_env() -> dict:
    """The environment of an OpenSees child: ours with :func:`library_path` prepended to
    ``LD_LIBRARY_PATH``."""
    env = dict(os.environ)
    lib = library_path()
    if lib is not None:
        env["LD_LIBRARY_PATH"] = os.pathsep.join(p for p in (lib, env.get("LD_LIBRARY_PATH")) if p)
    return env


@lru_cache(maxsize=1)
def _probe() -> bool:
    """Whether ``import openseespy.opensees`` succeeds in a child process."""
    try:
        done = subprocess.run(
            [sys.executable, "-c", "import openseespy.opensees"],
            env=_child_env(),
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            timeout=_PROBE_TIMEOUT_S,
        )
    except (OSError, subprocess.SubprocessError):
        return False
    return done.returncode == 0


def available() -> bool:
    """Whether OpenSeesPy can be imported in a child process started by :func:`run`.

    Never raises.  False when the environment variable ``BRIDGEVIB_NO_OPENSEES`` is set
    to a non-empty value other than "0"; the import probe itself runs once per process.

    Returns
    -------
    bool
    """
    if os.environ.get(DISABLE_ENV, "") not in ("", "0"):
        return False
    try:
        return _probe()
    except Exception:  # noqa: BLE001 - an optional benchmark must never break its caller
        return False


def run(
    spans_m,
    panels,
    EI_N_m2,
    mass_kg_m,
    damping_ratio,
    forces_N,
    offsets_m,
    speed_m_s,
    n_steps,
    timeout_s: float = 600.0,
) -> dict:
    """Integrate a moving-force crossing of a continuous beam in OpenSeesPy.

    The front force enters at x = 0 at t = 0 and the crossing ends when the last force
    leaves: dt = (sum(spans_m) + max(offsets_m)) / speed_m_s / n_steps.

    Parameters
    ----------
    spans_m : sequence of float
        Span lengths, m, from the first abutment.
    panels : sequence of int
        Equal elements (panels) in each span.
    EI_N_m2 : float
        Flexural rigidity, N m^2.
    mass_kg_m : float
        Mass per length, kg/m.
    damping_ratio : float
        Fraction of critical damping in the fundamental mode of the lumped model.
    forces_N : sequence of float
        Downward forces, N, front to back.
    offsets_m : sequence of float
        Distance of each force behind the front force, m.
    speed_m_s : float
        Speed, m/s, left to right.
    n_steps : int
        Integration steps for the whole crossing.
    timeout_s : float
        Wall-clock limit of the child process, s.

    Returns
    -------
    dict
        ``time_s`` (n_steps + 1 instants from t = 0, the first at rest), ``node_x_m`` (the
        free nodes, m from the first abutment), ``deflection_m`` and ``acceleration_m_s2``
        (n_steps + 1 rows by free nodes, m and m/s^2, positive downward), ``dt_s``,
        ``frequency_1_hz`` (OpenSees ``eigen`` of the lumped model), ``build_time_s``
        (model, load histories and eigen, s), ``wall_time_s`` (the analysis loop with the
        per-step reads of displacement and acceleration and the periodic resets of the
        rotations' velocities and accelerations, s) and ``opensees_version``
        (str, or None if not reported).

    Raises
    ------
    RuntimeError
        If the child process fails or times out.
    """
    case = dict(
        spans_m=[float(L) for L in spans_m],
        panels=[int(n) for n in panels],
        EI_N_m2=float(EI_N_m2),
        mass_kg_m=float(mass_kg_m),
        damping_ratio=float(damping_ratio),
        forces_N=[float(p) for p in forces_N],
        offsets_m=[float(o) for o in offsets_m],
        speed_m_s=float(speed_m_s),
        n_steps=int(n_steps),
    )
    try:
        done = subprocess.run(
            [sys.executable, str(Path(__file__).resolve()), "--child"],
            input=json.dumps(case),
            capture_output=True,
            text=True,
            env=_child_env(),
            timeout=timeout_s,
        )
    except subprocess.TimeoutExpired as exc:
        raise RuntimeError(f"the OpenSees child process exceeded {timeout_s:g} s") from exc
    if done.returncode != 0:
        raise RuntimeError(f"the OpenSees child process failed (exit {done.returncode}):\n" + done.stderr[-2000:])
    return json.loads(done.stdout)


# ----------------------------------------------------------------------------- child
def _node_positions(spans_m, panels) -> list:
    """Panel-point positions, m, from the first abutment (as ``ContinuousBeam.node_x_m``)."""
    xs, x0 = [0.0], 0.0
    for L, n in zip(spans_m, panels, strict=True):
        xs.extend(x0 + L * k / n for k in range(1, n + 1))
        x0 += L
    return xs


def _load_histories(node_x, forces_N, offsets_m, speed_m_s, dt, n_steps):
    """Consistent nodal loads of the moving forces at every instant.

    Returns
    -------
    ndarray, shape (n_steps + 1, n_nodes, 2)
        Vertical force (N, positive up) and moment (N m, counter-clockwise) at each node.
    """
    x = np.asarray(node_x)
    t = np.arange(n_steps + 1) * dt
    loads = np.zeros((t.size, x.size, 2))
    for P, off in zip(forces_N, offsets_m, strict=True):
        xp = speed_m_s * t - off
        on = np.nonzero((xp > 0.0) & (xp < x[-1]))[0]
        e = np.clip(np.searchsorted(x, xp[on], side="right"), 1, x.size - 1)  # element e-1..e
        h = x[e] - x[e - 1]
        s = (xp[on] - x[e - 1]) / h
        q = -P  # downward force in the upward y axis
        loads[on, e - 1, 0] += q * (1 - 3 * s**2 + 2 * s**3)
        loads[on, e - 1, 1] += q * h * s * (1 - s) ** 2
        loads[on, e, 0] += q * (3 * s**2 - 2 * s**3)
        loads[on, e, 1] -= q * h * s**2 * (1 - s)
    return loads


def _simulate(case: dict) -> dict:
    """Build and run the OpenSees model of ``case`` (the JSON of :func:`run`)."""
    import openseespy.opensees as ops

    t_build = time.perf_counter()
    spans, panels, n_steps = case["spans_m"], case["panels"], case["n_steps"]
    node_x = _node_positions(spans, panels)
    dt = (sum(spans) + max(case["offsets_m"])) / case["speed_m_s"] / n_steps
    supports = {sum(panels[:k]) for k in range(len(panels) + 1)}
    free = [i for i in range(len(node_x)) if i not in supports]
    tag = [i + 1 for i in range(len(node_x))]

    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    for i, x in enumerate(node_x):
        ops.node(tag[i], x, 0.0)
    for i in sorted(supports):
        ops.fix(tag[i], 1 if i == 0 else 0, 1, 0)
    ops.geomTransf("Linear", 1)
    # E = EI with I = 1 m^4; A = 1 m^2 is arbitrary, the axial DOFs decouple from bending
    for i in range(len(node_x) - 1):
        ops.element("elasticBeamColumn", i + 1, tag[i], tag[i + 1], 1.0, case["EI_N_m2"], 1.0, 1)
    for i in free:
        trib = 0.5 * ((node_x[i] - node_x[i - 1]) + (node_x[i + 1] - node_x[i]))
        ops.mass(tag[i], 0.0, case["mass_kg_m"] * trib, 0.0)

    omega_1 = math.sqrt(ops.eigen(1)[0])
    ops.rayleigh(2.0 * case["damping_ratio"] * omega_1, 0.0, 0.0, 0.0)

    loads = _load_histories(node_x, case["forces_N"], case["offsets_m"], case["speed_m_s"], dt, n_steps)
    series = 0
    for i in range(len(node_x)):
        for c in range(2):
            values = loads[:, i, c]
            if not values.any():
                continue
            series += 1
            ops.timeSeries("Path", series, "-dt", dt, "-values", *values.tolist())
            ops.pattern("Plain", series, series)
            ops.load(tag[i], 0.0, *((1.0, 0.0) if c == 0 else (0.0, 1.0)))

    ops.constraints("Plain")
    ops.numberer("RCM")
    ops.system("BandGeneral")
    ops.algorithm("Linear")
    ops.integrator("Newmark", 0.5, 1.0 / 6.0)
    ops.analysis("Transient")
    build_time = time.perf_counter() - t_build

    free_tags = [tag[i] for i in free]
    defl = [[0.0] * len(free)]
    accel = [[0.0] * len(free)]
    t_run = time.perf_counter()
    for step in range(n_steps):
        if ops.analyze(1, dt) != 0:
            raise RuntimeError(f"OpenSees analyze failed at step {step + 1}")
        if (step + 1) % _ROTATION_RESET_STEPS == 0:
            for n in tag:
                ops.setNodeVel(n, 3, 0.0, "-commit")
                ops.setNodeAccel(n, 3, 0.0, "-commit")
            ops.domainChange()  # the integrator re-reads the nodes' velocities and accelerations
        defl.append([-ops.nodeDisp(n, 2) for n in free_tags])
        accel.append([-ops.nodeAccel(n, 2) for n in free_tags])
    wall_time = time.perf_counter() - t_run

    try:
        version = str(ops.version())
    except Exception:  # noqa: BLE001 - older builds have no version()
        version = None
    ops.wipe()
    return dict(
        time_s=[k * dt for k in range(n_steps + 1)],
        dt_s=dt,
        node_x_m=[node_x[i] for i in free],
        deflection_m=defl,
        acceleration_m_s2=accel,
        frequency_1_hz=omega_1 / (2.0 * math.pi),
        build_time_s=build_time,
        wall_time_s=wall_time,
        opensees_version=version,
    )


def _child_main() -> None:
    """Child process: case JSON on stdin, result JSON on stdout.

    OpenSees writes banners and warnings from C++; file descriptor 1 is pointed at
    stderr while it runs so that stdout carries only the JSON.
    """
    case = json.loads(sys.stdin.read())
    json_out = os.fdopen(os.dup(1), "w")
    sys.stdout.flush()
    os.dup2(2, 1)
    result = _simulate(case)
    json.dump(result, json_out)
    json_out.flush()


# ----------------------------------------------------------------------------- main
def main() -> None:
    """Print a comparison of OpenSees and the continuous engine for the three-span
    64-80-64 ft bridge crossed by HS 20-44 axle forces at 26.82 m/s (N = 2000)."""
    from bridgevib import beam_preset, simulate_continuous
    from bridgevib.continuous import MovingForces
    from bridgevib.continuous.solver import SolverSettings

    if not available():
        print("OpenSeesPy is not available (pip install openseespy); nothing to compare.")
        return
    beam = beam_preset("three-span 64-80-64")
    loads = MovingForces(forces_N=(35.6e3, 142.3e3, 142.3e3), offsets_m=(0.0, 4.267, 13.411), speed_m_s=26.82)
    solver = SolverSettings(n_steps=2000)
    simulate_continuous(beam, loads, solver=solver)  # warm-up: Numba compiles on first use
    ours = simulate_continuous(beam, loads, solver=solver)
    theirs = run(
        beam.span_lengths_m,
        beam.panels_per_span,
        beam.EI_N_m2,
        beam.mass_per_length_kg_m,
        beam.damping_ratio,
        loads.forces_N,
        loads.offsets_m,
        loads.speed_m_s,
        solver.n_steps,
    )
    print(
        f"{beam.name}, {len(loads.forces_N)} moving forces at {loads.speed_m_s} m/s, "
        f"N = {solver.n_steps}; OpenSees {theirs['opensees_version']}"
    )
    print(f"f1: ours {beam.fundamental_frequency_hz:.6f} Hz, OpenSees {theirs['frequency_1_hz']:.6f} Hz")
    print(f"{'quantity':<14}{'peak ours':>14}{'peak OpenSees':>16}{'max |diff| / peak':>20}")
    for q, key in (("deflection", "deflection_m"), ("acceleration", "acceleration_m_s2")):
        a = np.column_stack([ours.history(q, lab) for lab in beam.node_labels])
        b = np.asarray(theirs[key])
        peak = np.abs(a).max()
        print(f"{q:<14}{peak:>14.6g}{np.abs(b).max():>16.6g}{np.abs(a - b).max() / peak:>20.3e}")
    print(
        f"wall time: ours (kernel) {ours.info['kernel_wall_time_s']:.4f} s, OpenSees "
        f"(analysis loop) {theirs['wall_time_s']:.4f} s, build {theirs['build_time_s']:.4f} s"
    )


if __name__ == "__main__":
    if sys.argv[1:] == ["--child"]:
        _child_main()
    else:
        main()
