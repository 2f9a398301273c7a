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

from typing import TYPE_CHECKING

from ._lazy import lazy_names
from ._version import __version__

#: The flat API, each name from its module, imported at first use (``import bridgevib`` and the
#: commands' ``--version`` and ``--help`` then load neither numba nor pandas).
_FROM = {
    ".case": ("build_case", "load_case", "run_case"),
    ".comfort": ("COMFORT_LIMIT_IN_S2", "COMFORT_LIMIT_M_S2", "exceeds_comfort_limit", "wright_walker_band"),
    ".continuous": (
        "BEAM_PRESETS",
        "SMOOTH",
        "VEHICLE_PRESETS",
        "ContinuousBeam",
        "InitialConditions",
        "MovingForces",
        "OutputRequest",
        "SolverSettings",
        "Traffic",
        "Vehicle",
        "VehicleEntry",
        "beam_preset",
        "bpr_beam",
        "platoon",
        "simulate_continuous",
        "three_span_bpr",
        "two_span_bpr",
        "vehicle_preset",
    ),
    ".errors": ("BridgevibError", "ConvergenceError", "InputError", "StabilityError"),
    ".plate": (
        "PlateBridge",
        "PlateParameters",
        "PlateSolver",
        "PlateVehicle",
        "bpr_bridge",
        "five_girder_bridge",
        "simulate_plate",
        "standard_vehicle",
        "static_response",
    ),
    ".results": ("Result", "signed_peak"),
    ".sections": ("SECTIONS", "Section", "section"),
    ".surface": (
        "ISO8608_GD_N0",
        "HalfSineProfile",
        "ISO8608Profile",
        "LevelSurface",
        "MeasuredProfile",
        "SurfaceProfile",
    ),
}
__getattr__, __dir__ = lazy_names(__name__, globals(), _FROM)

if TYPE_CHECKING:  # the same names, for type checkers and editors
    from .case import build_case, load_case, run_case
    from .comfort import COMFORT_LIMIT_IN_S2, COMFORT_LIMIT_M_S2, exceeds_comfort_limit, wright_walker_band
    from .continuous import (
        BEAM_PRESETS,
        SMOOTH,
        VEHICLE_PRESETS,
        ContinuousBeam,
        InitialConditions,
        MovingForces,
        OutputRequest,
        SolverSettings,
        Traffic,
        Vehicle,
        VehicleEntry,
        beam_preset,
        bpr_beam,
        platoon,
        simulate_continuous,
        three_span_bpr,
        two_span_bpr,
        vehicle_preset,
    )
    from .errors import BridgevibError, ConvergenceError, InputError, StabilityError
    from .plate import (
        PlateBridge,
        PlateParameters,
        PlateSolver,
        PlateVehicle,
        bpr_bridge,
        five_girder_bridge,
        simulate_plate,
        standard_vehicle,
        static_response,
    )
    from .results import Result, signed_peak
    from .sections import SECTIONS, Section, section
    from .surface import (
        ISO8608_GD_N0,
        HalfSineProfile,
        ISO8608Profile,
        LevelSurface,
        MeasuredProfile,
        SurfaceProfile,
    )

__all__ = [
    "__version__",
    "BridgevibError",
    "InputError",
    "ConvergenceError",
    "StabilityError",
    "Result",
    "signed_peak",
    "LevelSurface",
    "HalfSineProfile",
    "MeasuredProfile",
    "ISO8608Profile",
    "ISO8608_GD_N0",
    "SurfaceProfile",
    "Section",
    "SECTIONS",
    "section",
    "ContinuousBeam",
    "BEAM_PRESETS",
    "beam_preset",
    "three_span_bpr",
    "two_span_bpr",
    "bpr_beam",
    "Vehicle",
    "VEHICLE_PRESETS",
    "vehicle_preset",
    "InitialConditions",
    "SMOOTH",
    "SolverSettings",
    "simulate_continuous",
    "OutputRequest",
    "MovingForces",
    "Traffic",
    "VehicleEntry",
    "platoon",
    "PlateBridge",
    "PlateVehicle",
    "PlateSolver",
    "PlateParameters",
    "simulate_plate",
    "static_response",
    "bpr_bridge",
    "five_girder_bridge",
    "standard_vehicle",
    "load_case",
    "build_case",
    "run_case",
    "COMFORT_LIMIT_IN_S2",
    "COMFORT_LIMIT_M_S2",
    "wright_walker_band",
    "exceeds_comfort_limit",
]
