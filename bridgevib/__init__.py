"""bridgevib: highway bridges crossed by vehicles, after Aramraks (Purdue, 1975).

Two engines share one result model:

* the continuous engine (report section 2.3): :class:`ContinuousBeam`, :class:`Vehicle`,
  :func:`simulate_continuous`;
* the simple-span multi-girder engine (section 2.2): :class:`PlateBridge`,
  :class:`PlateVehicle`, :func:`simulate_plate`.

Case files (TOML) go through :func:`build_case` / :func:`run_case`; comfort criteria are in
:mod:`bridgevib.comfort`; plotting (matplotlib) in :mod:`bridgevib.plotting`, imported lazily.
See docs/architecture.md for the module map.
"""
from ._version import __version__
from .errors import BridgevibError, InputError, ConvergenceError, StabilityError
from .results import Result, signed_peak
from .surface import (LevelSurface, HalfSineProfile, MeasuredProfile, ISO8608Profile,
                      ISO8608_GD_N0, SurfaceProfile)
from .sections import Section, SECTIONS, section
from .continuous import (ContinuousBeam, BEAM_PRESETS, beam_preset, three_span_bpr, two_span_bpr, bpr_beam,
                         Vehicle, VEHICLE_PRESETS, vehicle_preset, InitialConditions, SMOOTH, SolverSettings,
                         simulate_continuous, OutputRequest, MovingForces)
from .plate import (PlateBridge, PlateVehicle, PlateSolver, PlateParameters, simulate_plate,
                    static_response, bpr_bridge, five_girder_bridge, standard_vehicle)
from .case import load_case, build_case, run_case
from .comfort import (COMFORT_LIMIT_IN_S2, COMFORT_LIMIT_M_S2, wright_walker_band,
                      exceeds_comfort_limit)

__all__ = [
    "__version__", "BridgevibError", "InputError", "ConvergenceError", "StabilityError",
    "Result", "signed_peak", "LevelSurface", "HalfSineProfile", "MeasuredProfile",
    "ISO8608Profile", "ISO8608_GD_N0", "SurfaceProfile", "Section", "SECTIONS", "section",
    "ContinuousBeam", "BEAM_PRESETS", "beam_preset", "three_span_bpr", "two_span_bpr", "bpr_beam",
    "Vehicle", "VEHICLE_PRESETS", "vehicle_preset", "InitialConditions", "SMOOTH",
    "SolverSettings", "simulate_continuous", "OutputRequest", "MovingForces",
    "PlateBridge", "PlateVehicle", "PlateSolver", "PlateParameters", "simulate_plate",
    "static_response", "bpr_bridge", "five_girder_bridge", "standard_vehicle",
    "load_case", "build_case", "run_case",
    "COMFORT_LIMIT_IN_S2", "COMFORT_LIMIT_M_S2", "wright_walker_band", "exceeds_comfort_limit",
]
