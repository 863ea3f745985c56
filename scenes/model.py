"""The scene contract: typed, frozen dataclasses that map one to one onto a TOML file.

A scene names the geometry, the fluid, the physics to simulate (``effects``), the numerics and
the outputs. It is the single contract read by the SPH solver (``sph``), the interFoam case
writer (``foam_cases``) and the comparison (``compare``). All values are SI: metres, seconds,
kilograms, pascals.

Each TOML table is a dataclass below; a TOML key is the field of the same name. Field metadata
carries the allowed range and the unit, which the loader (:mod:`scenes.loader`) checks and quotes
in its error messages.

Conventions
-----------
- x is horizontal, y is the elevation; gravity is ``fluid.g`` (a vector, default (0, -9.81)).
- A wall is a path of straight segments and circular arcs. The solid lies on the *right* of the
  direction of travel (``side = "right"``), on its left (``"left"``) or on both sides of a thin
  plate (``"both"``).
- Water regions are simple polygons (counter-clockwise or clockwise).
- Openings are straight segments on the domain box through which fluid may leave or enter
  (outlets, inlets, the atmosphere); later issues give them physics.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Optional

Point = tuple[float, float]


def spec(unit: str = "", lo: float | None = None, hi: float | None = None, *,
         lo_open: bool = False, hi_open: bool = False, doc: str = "", **kw):
    """Dataclass field with a unit and an allowed range, checked by the loader."""
    meta = {"unit": unit, "lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open, "doc": doc}
    return field(metadata=meta, **kw)


class Side(str, enum.Enum):
    """Where the solid lies relative to a wall path's direction of travel."""
    right = "right"
    left = "left"
    both = "both"


class OpeningKind(str, enum.Enum):
    atmosphere = "atmosphere"
    outlet = "outlet"
    inlet = "inlet"


class Kernel(str, enum.Enum):
    cubic_spline = "cubic_spline"
    wendland_c2 = "wendland_c2"


class Integrator(str, enum.Enum):
    verlet = "verlet"            # one force evaluation per step (DualSPHysics' Verlet)
    symplectic = "symplectic"    # two per step; stable with strong dissipation


class DtMode(str, enum.Enum):
    adaptive = "adaptive"
    fixed = "fixed"


# ----------------------------------------------------------------------------------------------
# geometry
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class LineTo:
    """A straight segment from the previous point to ``to`` [m]."""
    to: Point = spec("m", doc="the segment's end point (x, y)")


@dataclass(frozen=True, kw_only=True)
class ArcTo:
    """A circular arc from the previous point to ``to`` about ``center`` [m].

    Both end points must lie on the same circle (within 1e-6 of the radius). ``clockwise``
    chooses the direction of travel.
    """
    to: Point = spec("m", doc="the arc's end point (x, y)")
    center: Point = spec("m", doc="the circle's centre (x, y)")
    clockwise: bool = spec("-", default=False, doc="the direction of travel about the centre")


@dataclass(frozen=True, kw_only=True)
class Wall:
    """A rigid wall: a path from ``start`` through ``segments``."""
    name: str = spec("-", doc="the wall's name (an OpenFOAM patch name)")
    start: Point = spec("m", doc="the path's first point (x, y)")
    segments: tuple[LineTo | ArcTo, ...] = spec("-", doc="straight segments { to } and arcs { to, center }")
    side: Side = spec("-", default=Side.right, doc="where the solid lies: right or left of the direction "
                                                   "of travel, or both (a thin plate)")
    thickness: float = spec("m", 0.0, None, default=0.0,
                            doc="solid thickness for the VOF mesher (0: as thick as needed)")


@dataclass(frozen=True, kw_only=True)
class WaterRegion:
    """Water at rest at t = 0 inside a polygon [m].

    ``cut_by`` names radial gates whose skin plate bounds the region: the polygon's part on the
    trunnion side of the plate's circle is removed, so the water follows the curved plate exactly
    whatever the gate's parameters (:func:`scenes.geometry.water_polygon`)."""
    name: str = spec("-", doc="the region's name")
    polygon: tuple[Point, ...] = spec("m", doc="the corners (x, y) of a simple polygon")
    velocity: Point = spec("m/s", default=(0.0, 0.0), doc="the water's velocity (u, v) at t = 0")
    cut_by: tuple[str, ...] = spec("-", default=(), doc="radial gates whose skin plate bounds the region")


class HoleLayout(str, enum.Enum):
    """Which of a baffle's three holes are open (the paper's seven layouts, Table 3)."""
    bottom = "bottom"
    middle = "middle"
    surface = "surface"
    bottom_middle = "bottom+middle"
    bottom_surface = "bottom+surface"
    middle_surface = "middle+surface"
    all = "all"

    def open_holes(self) -> tuple[str, ...]:
        return ("bottom", "middle", "surface") if self is HoleLayout.all else tuple(self.value.split("+"))


@dataclass(frozen=True, kw_only=True)
class Baffle:
    """A thin vertical plate x = const from ``bottom`` to ``top`` with rectangular holes of height
    ``hole_height``; ``layout`` says which of the three holes (bottom edges at ``hole_bottoms``:
    bottom, middle, surface) are open. It becomes thin walls (``side = "both"``) between the open
    holes (:func:`scenes.geometry.all_walls`), named ``NAME`` + ``_0``, ``_1``, ... upwards."""
    name: str = spec("-", doc="the baffle's name; its plates are NAME_0, NAME_1, ... upwards")
    x: float = spec("m", doc="the plate's position")
    bottom: float = spec("m", doc="the plate's lower end (elevation)")
    top: float = spec("m", doc="the plate's upper end (elevation)")
    layout: HoleLayout = spec("-", default=HoleLayout.bottom, doc="which holes are open")
    hole_height: float = spec("m", 0.0, None, lo_open=True, default=3.0)
    hole_bottoms: tuple[float, float, float] = spec(
        "m", doc="bottom edge elevations of the bottom, middle and surface holes")
    thickness: float = spec("m", 0.0, None, default=0.0, doc="solid thickness for the VOF mesher")

    def holes(self) -> tuple[tuple[float, float], ...]:
        """(lower, upper) elevations of the open holes, ascending [m]."""
        names = ("bottom", "middle", "surface")
        return tuple(sorted((self.hole_bottoms[names.index(n)], self.hole_bottoms[names.index(n)]
                             + self.hole_height) for n in self.layout.open_holes()))


@dataclass(frozen=True, kw_only=True)
class RadialGate:
    """A radial (Tainter) gate: a skin plate, an arc of ``radius`` about a trunnion downstream of
    it, whose lip stands ``opening`` above the sill at (``sill_x``, ``sill``); the trunnion is
    ``trunnion_height`` above the sill; the plate ends at elevation ``top``. It becomes one thin
    wall (``side = "both"``) named NAME (:func:`scenes.geometry.all_walls`)."""
    name: str = spec("-", doc="the gate's name (its skin plate's wall name)")
    sill_x: float = spec("m", doc="x of the lip (and of the sill below it)")
    sill: float = spec("m", doc="sill elevation")
    opening: float = spec("m", 0.0, None, lo_open=True, doc="lip height above the sill")
    radius: float = spec("m", 0.0, None, lo_open=True)
    trunnion_height: float = spec("m", 0.0, None, lo_open=True, doc="trunnion above the sill")
    top: float = spec("m", doc="elevation of the skin plate's upper end")
    thickness: float = spec("m", 0.0, None, default=0.0, doc="solid thickness for the VOF mesher")

    @property
    def lip(self) -> Point:
        return (self.sill_x, self.sill + self.opening)

    @property
    def trunnion(self) -> Point:
        rise = self.trunnion_height - self.opening
        return (self.sill_x + (self.radius**2 - rise**2) ** 0.5, self.sill + self.trunnion_height)

    @property
    def lip_angle_deg(self) -> float:
        """Angle of the skin plate's tangent at the lip against the horizontal [deg]."""
        import math
        return math.degrees(math.acos((self.trunnion_height - self.opening) / self.radius))


@dataclass(frozen=True, kw_only=True)
class Opening:
    """A straight open boundary on the domain box, from ``start`` to ``end`` [m]."""
    name: str = spec("-", doc="the opening's name (an OpenFOAM patch name)")
    kind: OpeningKind = spec("-", doc="atmosphere, outlet or inlet")
    start: Point = spec("m", doc="one end (x, y), on a side of the domain box")
    end: Point = spec("m", doc="the other end (x, y), on the same side")


@dataclass(frozen=True, kw_only=True)
class Domain:
    """The box any fluid may occupy [m]; a fluid particle outside it stops the run."""
    lower: Point = spec("m", doc="the lower left corner (x, y)")
    upper: Point = spec("m", doc="the upper right corner (x, y)")


@dataclass(frozen=True, kw_only=True)
class Geometry:
    domain: Domain
    walls: tuple[Wall, ...]
    water: tuple[WaterRegion, ...]
    openings: tuple[Opening, ...] = ()
    baffles: tuple[Baffle, ...] = ()
    radial_gates: tuple[RadialGate, ...] = ()


# ----------------------------------------------------------------------------------------------
# fluid
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class Fluid:
    rho0: float = spec("kg/m^3", 0.0, None, lo_open=True, default=1000.0, doc="water density")
    nu: float = spec("m^2/s", 0.0, None, default=1.0e-6, doc="water kinematic viscosity")
    g: Point = spec("m/s^2", default=(0.0, -9.81), doc="gravity (g_x, g_y); |g| <= 1000 m/s^2")
    air_rho0: float = spec("kg/m^3", 0.0, None, lo_open=True, default=1.0,
                           doc="air density (VOF only)")
    air_nu: float = spec("m^2/s", 0.0, None, default=1.48e-5, doc="air kinematic viscosity (VOF only)")


# ----------------------------------------------------------------------------------------------
# effects: each present table is one effect to simulate; an absent one is not computed at all.
# The tables are declared by the effects themselves (sph.effects: one module per effect, with its
# parameters, equations and rules); ``Effects`` is assembled from them on first use.
# ----------------------------------------------------------------------------------------------
def _effects_table():
    import dataclasses
    from typing import Optional as _Opt

    from sph.effects import declarations

    def enabled(self) -> tuple[str, ...]:
        """Names of the effects the scene asks for, in composition order."""
        return tuple(name for name in self.__dataclass_fields__ if getattr(self, name) is not None)

    cls = dataclasses.make_dataclass(
        "Effects", [(d.name, _Opt[d.params], field(default=None)) for d in declarations()],
        namespace={"enabled": enabled, "__doc__": "The physics to simulate. A field left as None (a "
                   "table absent from TOML) is neither compiled nor evaluated."},
        frozen=True, kw_only=True)
    cls.__module__ = __name__
    return cls


def __getattr__(name: str):
    # PEP 562: the Effects table exists once the effect modules are imported, which import this
    # module for `spec` and the enums; assembling it on first use keeps the import order free
    if name == "Effects":
        cls = _effects_table()
        globals()["Effects"] = cls
        return cls
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ----------------------------------------------------------------------------------------------
# numerics
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class Numerics:
    dx: float = spec("m", 0.0, None, lo_open=True, doc="initial fluid particle spacing")
    h_over_dx: float = spec("-", 1.0, 3.0, default=1.3, doc="smoothing length h = h_over_dx * dx")
    kernel: Kernel = Kernel.wendland_c2
    c0: float = spec("m/s", 0.0, None, default=0.0,
                     doc="speed of sound; 0: c0_factor * reference_speed")
    c0_factor: float = spec("-", 1.0, 100.0, default=10.0)
    reference_speed: float = spec("m/s", 0.0, None, default=0.0,
                                  doc="largest expected flow speed; 0: sqrt(2 g H) of the water")
    cfl: float = spec("-", 0.0, 1.0, lo_open=True, default=0.2)
    integrator: Integrator = Integrator.verlet
    verlet_steps: int = spec("-", 1, 1000, default=40,
                             doc="an Euler step every verlet_steps steps (DualSPHysics: 40)")
    dt_mode: DtMode = DtMode.adaptive
    dt: float = spec("s", 0.0, None, default=0.0, doc="time step when dt_mode = 'fixed'")
    end_time: float = spec("s", 0.0, None, lo_open=True, default=1.0)
    max_density_deviation: float = spec("-", 0.0, 1.0, lo_open=True, default=0.1,
                                        doc="stop when |rho/rho0 - 1| exceeds this anywhere")
    vof_cell: float = spec("m", 0.0, None, default=0.0,
                           doc="VOF (interFoam) cell size; 0: 2.5 dx (foam_cases.default_cell)")
    vof_grading: float = spec("-", 0.0, 1.5, default=1.2,
                              doc="VOF row growth per row above the water's reach (rows grow from "
                                  "the cell size to 8 cells, then stay); at most 1: uniform rows")
    vof_fine_height: float = spec("m", 0.0, None, default=0.0,
                                  doc="height above the domain's bottom up to which VOF rows are "
                                      "the cell size; 0: the water's initial top plus its "
                                      "initial height")
    checkpoint_interval: float = spec("s", 0.0, None, default=0.0,
                                      doc="write a restart state every interval of simulated "
                                          "time (0: never); `sphvof run --resume` continues from it")


# ----------------------------------------------------------------------------------------------
# outputs
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class Probe:
    """A point where phi, u, v and p are sampled."""
    name: str = spec("-", doc="the probe's name")
    point: Point = spec("m", doc="where (x, y)")


@dataclass(frozen=True, kw_only=True)
class Sensor:
    """A wall pressure sensor as a laboratory mounts one: the mean gauge pressure over a face
    of ``diameter`` on a wall's surface, centred at ``point`` (compare.sensors)."""
    name: str = spec("-", doc="the sensor's name")
    point: Point = spec("m", doc="the centre of its face, on a wall's surface (x, y)")
    diameter: float = spec("m", 0.0, None, lo_open=True, default=0.008,
                           doc="the face's diameter: its length along the wall")
    rate: float = spec("Hz", 0.0, None, lo_open=True, default=20000.0,
                       doc="SPH samples per second (taken in the compiled time loop, at the first "
                           "step at or after each sample time); VOF writes every time step")
    normal: Optional[Point] = spec("-", default=None,
                                   doc="the direction into the water (default: away from the "
                                       "wall's solid side; needed on a plate, side = both)")


@dataclass(frozen=True, kw_only=True)
class Section:
    """A vertical line x = const from y_min to y_max (default: the domain's height)."""
    name: str = spec("-", doc="the section's name")
    x: float = spec("m", doc="the section's position")
    y_min: Optional[float] = spec("m", default=None, doc="its lower end (default: the domain's bottom)")
    y_max: Optional[float] = spec("m", default=None, doc="its upper end (default: the domain's top)")


@dataclass(frozen=True, kw_only=True)
class Front:
    """The surge front: the largest x of fluid in the band y_min <= y <= y_max."""
    name: str = spec("-", doc="the front's name")
    y_min: float = spec("m", doc="the band's lower edge")
    y_max: float = spec("m", doc="the band's upper edge")


@dataclass(frozen=True, kw_only=True)
class Outputs:
    times: tuple[float, ...] = ()
    interval: float = spec("s", 0.0, None, default=0.0,
                           doc="write fields every interval (used when times is empty)")
    sample_interval: float = spec("s", 0.0, None, lo_open=True, default=0.005,
                                  doc="probe, section and front sampling interval")
    probes: tuple[Probe, ...] = ()
    sensors: tuple[Sensor, ...] = ()
    sections: tuple[Section, ...] = ()
    fronts: tuple[Front, ...] = ()


@dataclass(frozen=True, kw_only=True)
class Reference:
    """Reference data a scene is compared with (``dataset`` names a loader in compare)."""
    dataset: str = spec("-", doc="the reference data set (a name of compare.experiments.DATASETS)")
    length: float = spec("m", 0.0, None, lo_open=True, doc="the dataset's length scale L")


# ----------------------------------------------------------------------------------------------
# report: what sphvof does with a scene's runs beyond writing them
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class CompareDefaults:
    """The defaults of ``sphvof compare`` for this scene (its options override them); 0 or an
    empty list: derived from the scene."""
    dx: float = spec("m", 0.0, None, default=0.0,
                     doc="SPH particle spacing of the comparison; 0: numerics.dx")
    cell: float = spec("m", 0.0, None, default=0.0,
                       doc="VOF cell size of the comparison; 0: numerics.vof_cell, else 2.5 dx")
    interval: float = spec("s", 0.0, None, default=0.0,
                           doc="field output interval of both runs (the comparison's time grid), "
                               "used when outputs.times is empty; 0: end_time / 100")
    times: tuple[float, ...] = spec("s", default=(),
                                    doc="snapshot and free-surface times; empty: end_time x 1/4, "
                                        "1/2, 3/4 and 1")


@dataclass(frozen=True, kw_only=True)
class CostDefaults:
    """The defaults of ``sphvof study cost`` for this scene (its options override them); 0:
    derived from the scene."""
    sph_dx: float = spec("m", 0.0, None, default=0.0,
                         doc="the coarsest SPH dx of the ladder; 0: numerics.dx x 2^(levels - 2)")
    cell: float = spec("m", 0.0, None, default=0.0,
                       doc="the coarsest VOF cell of the ladder; 0: the default cell x 2^(levels - 2)")
    end_time: float = spec("s", 0.0, None, default=0.0,
                           doc="simulated time of every run of the study; 0: numerics.end_time")
    option_dx: float = spec("m", 0.0, None, default=0.0,
                            doc="SPH dx of the option sweep; 0: the coarsest dx / 4")


@dataclass(frozen=True, kw_only=True)
class Report:
    """What the scene's runs are reported with: the post-processing of its kind (after
    ``sphvof run``, in ``sphvof compare`` and in the cost study) and the defaults of the
    comparison and the cost study. It does not change what the solvers simulate, so the run
    cache (compare.runs) keys runs without it."""
    kind: str = spec("-", default="none",
                     doc="the post-processing of the scene's kind: the name of a module of compare "
                         "that declares one (compare.postprocess.kinds(); `sphvof check` lists "
                         "them), or none")
    compare: CompareDefaults = spec("-", default=CompareDefaults(), doc="defaults of sphvof compare")
    cost: CostDefaults = spec("-", default=CostDefaults(), doc="defaults of sphvof study cost")


@dataclass(frozen=True, kw_only=True)
class Scene:
    name: str = spec("-", doc="1-64 letters, digits, '_' or '-': it names the output folder")
    description: str = spec("-", default="", doc="one line for `sphvof scenes`")
    geometry: Geometry
    fluid: Fluid = Fluid()
    effects: Effects
    numerics: Numerics
    outputs: Outputs = Outputs()
    reference: Optional[Reference] = None
    report: Report = spec("-", default=Report(), doc="the post-processing of the scene's kind and the defaults of sphvof compare and sphvof study cost")
    preset: str = ""  # filled by the loader: the preset that was applied
