"""The simple-span multi-girder engine (report section 2.2, Chapter III).

A slab on flexible girders (:mod:`.bridge`; Levy series x Rayleigh-Ritz, :mod:`.matrices`)
crossed by a single axle with one or two wheels, a sprung mass with bounce and roll
(:mod:`.vehicle`), undamped; the report's dimensionless form (:mod:`.dimensionless`);
:func:`simulate_plate` (:mod:`.simulate`); solution parameters (:mod:`.solver`); the
case-file tables (:mod:`.case`); Numba kernels in :mod:`._kernels`.
"""

from .bridge import (
    BPR_SLAB_WIDTH_FT,
    CONCRETE_MODULUS_PA,
    CONCRETE_POISSON,
    CONCRETE_UNIT_WEIGHT_N_M3,
    STEEL_SHEAR_MODULUS_PA,
    PlateBridge,
    bpr_bridge,
    five_girder_bridge,
)
from .dimensionless import PlateParameters
from .matrices import mass_matrix, natural_frequencies_Hz, static_response, stiffness_matrix, y_functions
from .simulate import QUANTITIES, highest_frequency_rad_s, simulate_plate
from .solver import MAX_FUNCTIONS, MAX_TERMS, PlateSolver
from .vehicle import TIRE_STIFFNESS_N_M, PlateVehicle, standard_vehicle

__all__ = [
    "BPR_SLAB_WIDTH_FT",
    "CONCRETE_MODULUS_PA",
    "CONCRETE_POISSON",
    "CONCRETE_UNIT_WEIGHT_N_M3",
    "STEEL_SHEAR_MODULUS_PA",
    "PlateBridge",
    "bpr_bridge",
    "five_girder_bridge",
    "PlateParameters",
    "mass_matrix",
    "natural_frequencies_Hz",
    "static_response",
    "stiffness_matrix",
    "y_functions",
    "highest_frequency_rad_s",
    "QUANTITIES",
    "simulate_plate",
    "MAX_FUNCTIONS",
    "MAX_TERMS",
    "PlateSolver",
    "TIRE_STIFFNESS_N_M",
    "PlateVehicle",
    "standard_vehicle",
]
