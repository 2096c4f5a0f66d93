"""Options of the imb_noble components (import-light: attrs only). docs/imb_noble.md explains each choice."""

from __future__ import annotations

import attrs
from hybrid2d_core.errors import SceneError
from hybrid2d_core.scene import in_range, non_negative

SOLID_FRACTIONS = ("exact", "subcell", "distance")
WEIGHTINGS = ("auto", "noble", "fraction", "viscous")
OPERATORS = ("auto", "noble", "superposition", "odd_bounce", "odd_bounce_reset")
BUOYANCY = ("auto", "explicit", "none")


def _one_of(choices):
    def check(instance, attribute, value):
        if value not in choices:
            raise SceneError(attribute.name, value, f"must be one of {choices}")

    return check


def _subcells(instance, attribute, value):
    if not (isinstance(value, int) and 1 <= value <= 64):
        raise SceneError(attribute.name, value, "must be an integer in [1, 64]")


@attrs.frozen
class CouplerParams:
    """Options of the "imb_noble" coupler.

    ``solid_fraction``: "exact" (closed-form area of the disc-square intersection), "subcell" (share of
    ``subcells`` x ``subcells`` sample points inside the disc) or "distance" (the ramp clip(r + 1/2 - d, 0, 1) of
    the distance d from the disc centre to the cell centre, in cells).
    ``solid_operator``: "odd_bounce" (the odd part of the populations bounced back about the solid's momentum, the
    even part the fluid's own, the body force weighted by 1 - eps; in fully covered cells a tenth of the momentum
    set to the solid's, the rest reflected; fixed discs only), "odd_bounce_reset" (the same with the momentum of
    fully covered cells set to the solid's; for moving discs), "noble" (bounce-back of the non-equilibrium part,
    Noble & Torczynski 1998) or "superposition" (Owen et al. 2011, after Holdych 2003); "auto" (default):
    "odd_bounce" when every disc is fixed, else "noble".
    ``weighting``: "viscous" (B / (1 - B) = kappa (tau - 1/2) eps / (1 - eps)), "noble" (B = eps (tau - 1/2) /
    ((1 - eps) + (tau - 1/2)), Noble & Torczynski 1998, thesis Eq. 2.40) or "fraction" (B = eps); "auto"
    (default): "viscous" with the odd bounce-backs, else "noble".
    With a TRT fluid, the odd bounce-backs and the viscous weighting give a drag that does not move with tau, on
    fixed ("odd_bounce") and on moving discs ("odd_bounce_reset"; docs/imb_noble.md); the coupler warns about the
    other combinations in scenes of fixed discs.
    ``buoyancy``: "auto" adds the Archimedes force -rho_f A g (A = pi r^2 per unit depth, g the particles'
    gravity) when the fluid carries no body force, and nothing when it does (its pressure gradient then reaches
    the discs through the solid term); "explicit" always adds it; "none" never does.
    ``hydrodynamic_ratio`` and ``hydrodynamic_reduction`` [m]: the fluid sees each disc of contact radius r as a
    disc of the hydrodynamic radius r_h = hydrodynamic_ratio r - hydrodynamic_reduction (defaults 1 and 0: the
    contact radius), so that the pores of a 2D packing of touching discs stay open (docs/imb_noble.md,
    "Hydrodynamic radius"). The contacts, the mass and the explicit buoyancy keep the contact radius.
    """

    solid_fraction: str = attrs.field(default="exact", validator=_one_of(SOLID_FRACTIONS))
    subcells: int = attrs.field(default=8, validator=_subcells)
    weighting: str = attrs.field(default="auto", validator=_one_of(WEIGHTINGS))
    solid_operator: str = attrs.field(default="auto", validator=_one_of(OPERATORS))
    buoyancy: str = attrs.field(default="auto", validator=_one_of(BUOYANCY))
    hydrodynamic_ratio: float = attrs.field(default=1.0, converter=float,
                                            validator=in_range(0.0, 1.0, low_open=True))
    hydrodynamic_reduction: float = attrs.field(default=0.0, converter=float, validator=non_negative)

    def hydrodynamic_radius(self, radius):
        """r_h = hydrodynamic_ratio r - hydrodynamic_reduction, the radius the fluid sees (array or number)."""
        if self.hydrodynamic_ratio == 1.0 and self.hydrodynamic_reduction == 0.0:
            return radius
        return self.hydrodynamic_ratio * radius - self.hydrodynamic_reduction


@attrs.frozen
class ObserverParams:
    """Options of the "solid_fraction" and "hydrodynamic_load" observers: the netCDF group ``name``
    (default: the observer's kind)."""

    name: str | None = attrs.field(default=None)


def _non_negative_int(instance, attribute, value):
    if not (isinstance(value, int) and value >= 0):
        raise SceneError(attribute.name, value, "must be an integer >= 0 (a disc index)")


def _optional_positive(instance, attribute, value):
    if value is not None and not (isinstance(value, (int, float)) and value > 0):
        raise SceneError(attribute.name, value, "must be a number > 0 [m/s] or absent")


@attrs.frozen
class DragCoefficientParams:
    """Options of the "drag_coefficient" observer: the index of the ``disc`` and the reference ``velocity`` U
    [m/s] (default: the fluid's ``reference_velocity``). The drag is the force component along
    ``direction`` (default +x), the lift the component 90 degrees anticlockwise from it. ``name``: the netCDF
    group (default "drag_coefficient")."""

    disc: int = attrs.field(default=0, validator=_non_negative_int)
    name: str | None = attrs.field(default=None)
    velocity: float | None = attrs.field(default=None, validator=_optional_positive)
    direction: tuple[float, float] = attrs.field(default=(1.0, 0.0), converter=lambda v: tuple(float(x) for x in v))

    @direction.validator
    def _check_direction(self, attribute, value):
        if len(value) != 2 or (value[0] == 0 and value[1] == 0):
            raise SceneError(attribute.name, value, "must be a non-zero vector [x, y]")
