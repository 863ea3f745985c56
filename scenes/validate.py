"""Checks of a whole scene that no single field can make: geometry, effect combinations, outputs.

Each failure raises :class:`scenes.loader.SceneError` naming the key, the value and what is allowed.
"""

from __future__ import annotations

import math

import numpy as np

from . import geometry as geo
from .model import DtMode, Scene

MIN_PARTICLES_ACROSS_OPENING = 3


def _err(msg: str):
    from .loader import SceneError
    raise SceneError(msg)


def validate(scene: Scene) -> None:
    _validate_geometry(scene)
    _validate_effects(scene)
    _validate_numerics(scene)
    _validate_outputs(scene)


def _validate_geometry(scene: Scene) -> None:
    g = scene.geometry
    (x0, y0), (x1, y1) = g.domain.lower, g.domain.upper
    if not (x1 > x0 and y1 > y0):
        _err(f"geometry.domain: lower {g.domain.lower} must lie below and left of upper "
             f"{g.domain.upper}; allowed: lower < upper in x and y")
    if not g.water:
        _err("geometry.water: no water region; allowed: at least one [[geometry.water]] polygon")
    _validate_structures(scene)
    walls = geo.all_walls(g)
    names = [w.name for w in walls]
    if len(set(names)) != len(names):
        _err(f"geometry.walls: duplicate names {names} (baffles and gates included); allowed: unique names")
    for k, wall in enumerate(g.walls):
        if not wall.segments:
            _err(f"geometry.walls[{k}].segments: empty for wall {wall.name!r}; allowed: at least one")
        for seg_k, r0, r1 in geo.arc_radius_mismatch(wall):
            _err(f"geometry.walls[{k}].segments[{seg_k}]: arc ends are {r0:.6g} m and {r1:.6g} m from "
                 f"the centre; allowed: both ends on one circle (equal radii)")
    dx = scene.numerics.dx
    for k, region in enumerate(g.water):
        key = f"geometry.water[{k}].polygon"
        if len(region.polygon) < 3:
            _err(f"{key}: {len(region.polygon)} points; allowed: at least 3")
        gate_names = [gt.name for gt in g.radial_gates]
        for name in region.cut_by:
            if name not in gate_names:
                _err(f"geometry.water[{k}].cut_by: {name!r} is not a radial gate; allowed: "
                     f"{', '.join(gate_names) or 'none (the scene has no [[geometry.radial_gates]])'}")
        if geo.polygon_area(region.polygon) <= 0.0:
            _err(f"{key}: the polygon of {region.name!r} has zero area; allowed: a simple polygon")
        for p in region.polygon:
            if not (x0 - 1e-12 <= p[0] <= x1 + 1e-12 and y0 - 1e-12 <= p[1] <= y1 + 1e-12):
                _err(f"{key}: point {tuple(p)} of {region.name!r} is outside the domain "
                     f"{g.domain.lower}-{g.domain.upper}; allowed: inside geometry.domain")
        # no wall may pass through the inside of a water region (touching its edge is fine)
        polygon = geo.water_polygon(g, region)
        for wall in walls:
            pts, _ = geo.sample_path(wall, dx / 4)
            if len(pts) == 0:
                continue
            inside = geo.points_in_polygon(pts, polygon)
            deep = inside & (geo.distance_to_polygon_edges(pts, polygon) > 0.5 * dx)
            if deep.any():
                p = pts[np.argmax(deep)]
                _err(f"{key}: water region {region.name!r} lies across wall {wall.name!r} at "
                     f"({p[0]:.4g}, {p[1]:.4g}); allowed: water on the fluid side of every wall")
    for k, op in enumerate(g.openings):
        for end in (op.start, op.end):
            if not (x0 - 1e-9 <= end[0] <= x1 + 1e-9 and y0 - 1e-9 <= end[1] <= y1 + 1e-9):
                _err(f"geometry.openings[{k}]: point {end} of {op.name!r} is outside the domain; "
                     "allowed: on the domain box")
    gap, where = narrowest_opening(scene)
    if gap is not None and gap < MIN_PARTICLES_ACROSS_OPENING * dx:
        _err(f"numerics.dx: {dx:g} m puts {gap / dx:.1f} particles across the narrowest opening "
             f"({gap:.4g} m {where}); allowed: dx <= {gap / MIN_PARTICLES_ACROSS_OPENING:.4g} m "
             f"({MIN_PARTICLES_ACROSS_OPENING} particles across)")


def _validate_structures(scene: Scene) -> None:
    g = scene.geometry
    (x0, _), (x1, _) = g.domain.lower, g.domain.upper
    for k, b in enumerate(g.baffles):
        key = f"geometry.baffles[{k}]"
        if not x0 < b.x < x1:
            _err(f"{key}.x: {b.x:g} m; allowed: inside the domain ({x0:g}, {x1:g}) m")
        if not b.top > b.bottom:
            _err(f"{key}.top: {b.top:g} m <= bottom {b.bottom:g} m; allowed: top > bottom")
        holes = b.holes()
        for lo, hi in holes:
            if lo < b.bottom - 1e-9 or hi > b.top + 1e-9:
                _err(f"{key}.hole_bottoms: a hole {lo:g}-{hi:g} m of layout {b.layout.value!r} leaves "
                     f"the plate {b.bottom:g}-{b.top:g} m; allowed: holes inside the plate")
        for (lo0, hi0), (lo1, hi1) in zip(holes, holes[1:]):
            if lo1 < hi0 - 1e-9:
                _err(f"{key}.hole_bottoms: holes {lo0:g}-{hi0:g} m and {lo1:g}-{hi1:g} m overlap; "
                     f"allowed: separate holes of height {b.hole_height:g} m")
    for k, gt in enumerate(g.radial_gates):
        key = f"geometry.radial_gates[{k}]"
        rise = gt.trunnion_height - gt.opening
        if not abs(rise) < gt.radius:
            _err(f"{key}.trunnion_height: {gt.trunnion_height:g} m puts the trunnion {rise:g} m above the "
                 f"lip with radius {gt.radius:g} m; allowed: |trunnion_height - opening| < radius")
        if not gt.lip[1] < gt.top < gt.trunnion[1] + gt.radius:
            _err(f"{key}.top: {gt.top:g} m; allowed: between the lip ({gt.lip[1]:g} m) and the top "
                 f"of the gate's circle ({gt.trunnion[1] + gt.radius:g} m)")


def narrowest_opening(scene: Scene) -> tuple[float | None, str]:
    """The smallest distance between two different walls, and where it is. Where two walls touch
    or cross (a corner, a T-junction, a plate set into the bed: closer than dx/2) they form one
    boundary there, so points within 3 dx of each such contact are not an opening."""
    walls = geo.all_walls(scene.geometry)
    if len(walls) < 2:
        return None, ""
    dx = scene.numerics.dx
    sampled = [(w.name, geo.sample_path(w, dx / 4)[0]) for w in walls]
    best, where = math.inf, ""
    for a in range(len(sampled)):
        for b in range(a + 1, len(sampled)):
            (na, pa), (nb, pb) = sampled[a], sampled[b]
            for _ in range(16):  # peel off contacts one at a time
                if len(pa) == 0 or len(pb) == 0:
                    break
                d, pi, pj = _closest(pa, pb)
                if d >= dx / 2:
                    if d < best:
                        mid = 0.5 * (pi + pj)
                        best = d
                        where = f"between walls {na!r} and {nb!r} near ({mid[0]:.4g}, {mid[1]:.4g})"
                    break
                contact = 0.5 * (pi + pj)
                pa = pa[np.hypot(*(pa - contact).T) > 3 * dx]
                pb = pb[np.hypot(*(pb - contact).T) > 3 * dx]
    return (best, where) if math.isfinite(best) else (None, "")


def _closest(pa: np.ndarray, pb: np.ndarray):
    best, bi, bj = math.inf, None, None
    for start in range(0, len(pa), 2048):
        blk = pa[start:start + 2048]
        d2 = ((blk[:, None, :] - pb[None, :, :]) ** 2).sum(-1)
        k = int(np.argmin(d2))
        if d2.flat[k] < best:
            i, j = divmod(k, len(pb))
            best, bi, bj = float(d2.flat[k]), blk[i], pb[j]
    return math.sqrt(best), bi, bj


def _validate_effects(scene: Scene) -> None:
    e = scene.effects
    if e.tait_eos is None:
        _err("effects.tait_eos: missing; allowed: an [effects.tait_eos] table "
             "(the equation of state closes the weakly compressible model)")
    dens = [n for n in ("summation_density", "continuity_density") if getattr(e, n) is not None]
    if len(dens) != 1:
        _err(f"effects: density by {dens or 'nothing'}; allowed: exactly one of "
             "[effects.summation_density] or [effects.continuity_density]")
    diff = [n for n in ("molteni_colagrossi_diffusion", "fourtakas_diffusion") if getattr(e, n) is not None]
    if len(diff) > 1:
        _err(f"effects: two density diffusion terms {diff}; allowed: at most one")
    if diff and e.continuity_density is None:
        _err(f"effects.{diff[0]}: needs [effects.continuity_density]; allowed: delta-SPH diffusion "
             "only with density from continuity (summation density is not evolved)")
    walls = [n for n in ("repulsive_wall", "dynamic_boundary") if getattr(e, n) is not None]
    if geo.all_walls(scene.geometry) and len(walls) != 1:
        _err(f"effects: wall treatment {walls or 'none'}; allowed: exactly one of "
             "[effects.repulsive_wall] or [effects.dynamic_boundary] when the scene has walls")
    ch = e.constant_head_inflow
    if ch is not None:
        from .model import OpeningKind
        ops = {op.name: op for op in scene.geometry.openings}
        inlets = [n for n, op in ops.items() if op.kind is OpeningKind.inlet]
        op = ops.get(ch.opening)
        if op is None or op.kind is not OpeningKind.inlet:
            allowed = ", ".join(inlets) or "none (add a [[geometry.openings]] with kind = 'inlet')"
            _err(f"effects.constant_head_inflow.opening: {ch.opening!r} is not an inlet opening; "
                 f"allowed: {allowed}")
        (x0, _), (x1, _) = scene.geometry.domain.lower, scene.geometry.domain.upper
        vertical = abs(op.start[0] - op.end[0]) < 1e-9 and (abs(op.start[0] - x0) < 1e-9 or abs(op.start[0] - x1) < 1e-9)
        if not vertical:
            _err(f"geometry.openings {ch.opening!r}: {op.start}-{op.end}; allowed for constant_head_inflow: "
                 "a vertical segment on the domain's left or right side")
        lo, hi = sorted((op.start[1], op.end[1]))
        if not lo < ch.level <= hi + 1e-9:
            _err(f"effects.constant_head_inflow.level: {ch.level:g} m; allowed: above the opening's bottom "
                 f"{lo:g} m and at most its top {hi:g} m")
        support = 2.0 * scene.numerics.h_over_dx * scene.numerics.dx
        if ch.zone_width < support:
            _err(f"effects.constant_head_inflow.zone_width: {ch.zone_width:g} m; allowed: at least the "
                 f"kernel support 2 h = {support:g} m (the fluid beside the buffer must see a full one)")
    rw = e.repulsive_wall
    if rw is not None and rw.n1 <= rw.n2:
        _err(f"effects.repulsive_wall.n1: {rw.n1:g} with n2 = {rw.n2:g}; allowed: n1 > n2 "
             "(otherwise the force attracts)")


def _validate_numerics(scene: Scene) -> None:
    n = scene.numerics
    if n.dt_mode is DtMode.fixed and n.dt <= 0.0:
        _err(f"numerics.dt: {n.dt:g} with dt_mode = 'fixed'; allowed: dt > 0 s")
    if n.dt_mode is DtMode.fixed and n.dt > n.end_time:
        _err(f"numerics.dt: {n.dt:g} s exceeds end_time {n.end_time:g} s; allowed: dt <= end_time")


def _validate_outputs(scene: Scene) -> None:
    o = scene.outputs
    for k, t in enumerate(o.times):
        # times after end_time are allowed and not reached: a shortened run (--set
        # numerics.end_time=...) keeps the scene's output times up to its end
        if not 0.0 <= t:
            _err(f"outputs.times[{k}]: {t:g} s; allowed: t >= 0 s")
    if list(o.times) != sorted(o.times):
        _err("outputs.times: not increasing; allowed: increasing times")
    (x0, y0), (x1, y1) = scene.geometry.domain.lower, scene.geometry.domain.upper
    for k, s in enumerate(o.sections):
        if not x0 <= s.x <= x1:
            _err(f"outputs.sections[{k}].x: {s.x:g} m; allowed: inside the domain [{x0:g}, {x1:g}] m")
    for k, p in enumerate(o.probes):
        if not (x0 <= p.point[0] <= x1 and y0 <= p.point[1] <= y1):
            _err(f"outputs.probes[{k}].point: {p.point}; allowed: inside the domain")
    for k, f in enumerate(o.fronts):
        if not f.y_max > f.y_min:
            _err(f"outputs.fronts[{k}]: y_max {f.y_max:g} <= y_min {f.y_min:g}; allowed: y_max > y_min")
    names = [x.name for x in (*o.probes, *o.sections, *o.fronts)]
    if len(set(names)) != len(names):
        _err(f"outputs: duplicate probe/section/front names in {names}; allowed: unique names")
