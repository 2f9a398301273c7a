"""Options of the continuous model itself (not of its numerical solution)."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import InputError

__all__ = ["ModelOptions"]


@dataclass(frozen=True)
class ModelOptions:
    """How the axles are coupled to the bridge.

    Parameters
    ----------
    axles_feel_nodal_deflections : bool
        True (default), the complete coupling: an axle's tire shortening includes the
        bridge's deflection under it from the nodal deflections (the chord between the
        loaded panel's end nodes and the panel's bending by the nodal moments, the y_P of
        eq. 2-77) as well as the loaded panel's bending under the axle forces.  False: the
        axles feel only the bending of the loaded panel under their own forces, not the
        nodal deflections.  That is what the report's two-span program evidently computed
        (docs/continuous_model.md, "Two-span bridges"); it is accepted on two-span bridges
        only, where it reproduces Chapter V.
    """

    axles_feel_nodal_deflections: bool = True

    def __post_init__(self):
        if not isinstance(self.axles_feel_nodal_deflections, bool):
            raise InputError("axles_feel_nodal_deflections", self.axles_feel_nodal_deflections, "true or false")

    def check(self, n_spans: int) -> None:
        """Refuse the report's two-span simplification on a bridge of other than two spans."""
        if not self.axles_feel_nodal_deflections and n_spans != 2:
            raise InputError(
                "axles_feel_nodal_deflections",
                False,
                f"true on a bridge of {n_spans} spans (false, the report's two-span program, is accepted "
                "on two-span bridges only)",
            )


#: The complete coupling.
COMPLETE = ModelOptions()
