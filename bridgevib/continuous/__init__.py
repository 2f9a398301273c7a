"""The continuous-bridge engine (report section 2.3, Chapters IV-V).

A lumped-mass continuous beam with viscous dashpots (:mod:`.beam`, coefficients by modified
moment distribution), crossed by a one-, two- or three-axle tractor-trailer unit with tire
springs, suspension springs and interleaf friction (:mod:`.vehicle`), from smooth or
oscillating initial conditions (:mod:`.initial`), one at a time or several at once
(:mod:`.traffic`: trucks meeting, platoons); :func:`simulate_continuous`
(:mod:`.simulate`); the case-file tables (:mod:`.case`); Numba kernels in :mod:`._kernels`.
"""

from ..results import OutputRequest
from .beam import BEAM_PRESETS, BeamCoefficients, ContinuousBeam, beam_preset, bpr_beam, three_span_bpr, two_span_bpr
from .initial import SMOOTH, InitialConditions
from .model import ModelOptions
from .simulate import QUANTITIES, Crossing, MovingForces, check_crossing, prepare_crossing, simulate_continuous
from .solver import SolverSettings
from .traffic import Traffic, VehicleEntry, platoon
from .vehicle import VEHICLE_PRESETS, Vehicle, vehicle_preset

__all__ = [
    "BEAM_PRESETS",
    "BeamCoefficients",
    "ContinuousBeam",
    "beam_preset",
    "bpr_beam",
    "three_span_bpr",
    "two_span_bpr",
    "SMOOTH",
    "InitialConditions",
    "MovingForces",
    "OutputRequest",
    "QUANTITIES",
    "check_crossing",
    "prepare_crossing",
    "Crossing",
    "ModelOptions",
    "simulate_continuous",
    "SolverSettings",
    "Traffic",
    "VehicleEntry",
    "platoon",
    "VEHICLE_PRESETS",
    "Vehicle",
    "vehicle_preset",
]
