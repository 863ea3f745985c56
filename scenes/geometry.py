"""Geometry helpers shared by both solvers: sampling wall paths, polygons, distances. SI metres."""

from __future__ import annotations

import math

import numpy as np

from .model import ArcTo, Side, Wall


def _arc_angles(p0, seg: ArcTo) -> tuple[float, float, float]:
    cx, cy = seg.center
    a0 = math.atan2(p0[1] - cy, p0[0] - cx)
    a1 = math.atan2(seg.to[1] - cy, seg.to[0] - cx)
    sweep = a1 - a0
    if seg.clockwise:
        while sweep >= 0.0:
            sweep -= 2 * math.pi
    else:
        while sweep <= 0.0:
            sweep += 2 * math.pi
    radius = math.hypot(p0[0] - cx, p0[1] - cy)
    return a0, sweep, radius


def path_pieces(wall: Wall):
    """Yield (kind, data) pieces of a wall path: ('line', (p0, p1)) or ('arc', (c, r, a0, sweep))."""
    p0 = wall.start
    for seg in wall.segments:
        if isinstance(seg, ArcTo):
            a0, sweep, radius = _arc_angles(p0, seg)
            yield "arc", (seg.center, radius, a0, sweep)
        else:
            yield "line", (p0, seg.to)
        p0 = seg.to


def path_length(wall: Wall) -> float:
    """Length of the wall path [m]."""
    total = 0.0
    for kind, data in path_pieces(wall):
        if kind == "line":
            (x0, y0), (x1, y1) = data
            total += math.hypot(x1 - x0, y1 - y0)
        else:
            _, radius, _, sweep = data
            total += abs(sweep) * radius
    return total


def path_extent(wall: Wall) -> tuple[float, float, float, float]:
    """(x_min, y_min, x_max, y_max) enclosing the wall path; an arc counts its whole circle."""
    xs, ys = [wall.start[0]], [wall.start[1]]
    for seg in wall.segments:
        xs.append(seg.to[0])
        ys.append(seg.to[1])
        if isinstance(seg, ArcTo):
            r = math.hypot(seg.to[0] - seg.center[0], seg.to[1] - seg.center[1])
            xs += [seg.center[0] - r, seg.center[0] + r]
            ys += [seg.center[1] - r, seg.center[1] + r]
    return min(xs), min(ys), max(xs), max(ys)


# the outward unit normal of each side of the domain box
BOX_NORMALS = {"left": (-1.0, 0.0), "right": (1.0, 0.0), "bottom": (0.0, -1.0), "top": (0.0, 1.0)}


def box_side(domain, start, end, tol: float = 1e-9) -> str | None:
    """The side of the domain box ('left', 'right', 'bottom', 'top') on which the segment
    ``start``-``end`` lies, or None: where an opening is, for every solver and check."""
    (x0, y0), (x1, y1) = domain.lower, domain.upper
    for name, axis, value in (("left", 0, x0), ("right", 0, x1), ("bottom", 1, y0), ("top", 1, y1)):
        if abs(start[axis] - value) < tol and abs(end[axis] - value) < tol:
            return name
    return None


def path_polyline(wall: Wall, spacing: float) -> np.ndarray:
    """Vertices of the wall path with arcs sampled at most ``spacing`` apart, shape (M, 2)."""
    pts = [np.asarray(wall.start, float)]
    for kind, data in path_pieces(wall):
        if kind == "line":
            pts.append(np.asarray(data[1], float))
        else:
            (cx, cy), r, a0, sweep = data
            n = max(8, math.ceil(abs(sweep) * r / spacing))
            ang = a0 + sweep * np.arange(1, n + 1) / n
            pts.extend(np.column_stack([cx + r * np.cos(ang), cy + r * np.sin(ang)]))
    return np.array(pts)


def nearest_on_paths(walls, points: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(foot (n, 2), distance (n,), index into ``walls``) of each point's nearest point on the
    wall paths: exact on their polylines (:func:`path_polyline`, arcs at ``spacing``), whose
    pieces are cut to at most ``spacing`` so that the 8 pieces with the nearest midpoints hold
    the nearest point (a foot at a vertex where two pieces meet, as at a corner, is that vertex)."""
    from scipy.spatial import cKDTree
    pts = np.asarray(points, float).reshape(-1, 2)
    a_all, b_all, owner = [], [], []
    for k, wall in enumerate(walls):
        line = path_polyline(wall, spacing)
        for p0, p1 in zip(line[:-1], line[1:]):
            n = max(1, math.ceil(math.hypot(*(p1 - p0)) / spacing))
            s = np.arange(n + 1)[:, None] / n
            cut = p0 + s * (p1 - p0)
            a_all.append(cut[:-1])
            b_all.append(cut[1:])
            owner.append(np.full(n, k))
    if not a_all or not len(pts):
        return np.zeros((len(pts), 2)), np.full(len(pts), np.inf), np.full(len(pts), -1)
    a, b, owner = np.vstack(a_all), np.vstack(b_all), np.concatenate(owner)
    k_near = min(8, len(a))
    _, cand = cKDTree(0.5 * (a + b)).query(pts, k=k_near)
    cand = cand.reshape(len(pts), k_near)
    ca, ab = a[cand], b[cand] - a[cand]                      # (n, k, 2)
    u = np.einsum("nkd,nkd->nk", pts[:, None, :] - ca, ab) / np.maximum(np.einsum("nkd,nkd->nk", ab, ab), 1e-300)
    feet = ca + np.clip(u, 0.0, 1.0)[..., None] * ab
    d = np.hypot(*(feet - pts[:, None, :]).transpose(2, 0, 1))
    best = np.argmin(d, axis=1)
    rows = np.arange(len(pts))
    return feet[rows, best], d[rows, best], owner[cand[rows, best]]


def arc_radius_mismatch(wall: Wall) -> list[tuple[int, float, float]]:
    """(segment index, radius at start, radius at end) of arcs whose ends are not on one circle."""
    bad = []
    p0 = wall.start
    for k, seg in enumerate(wall.segments):
        if isinstance(seg, ArcTo):
            r0 = math.hypot(p0[0] - seg.center[0], p0[1] - seg.center[1])
            r1 = math.hypot(seg.to[0] - seg.center[0], seg.to[1] - seg.center[1])
            if abs(r0 - r1) > 1e-6 * max(1.0, r0):
                bad.append((k, r0, r1))
        p0 = seg.to
    return bad


def sample_path(wall: Wall, spacing: float, offset: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Points along the wall path, offset by ``offset`` to the path's right (negative: left),
    about ``spacing`` apart, and the unit right-hand normals there.

    Each piece is sampled at its own mid-spaced points (no point on a vertex), so two pieces
    never share a point; at a convex corner of the offset curve the gap is filled with an arc
    of radius |offset| about the vertex.
    """
    pts, nrm = [], []
    prev_dir = None
    for kind, data in path_pieces(wall):
        if kind == "line":
            (x0, y0), (x1, y1) = data
            length = math.hypot(x1 - x0, y1 - y0)
            if length == 0.0:
                continue
            tx, ty = (x1 - x0) / length, (y1 - y0) / length
            nx, ny = ty, -tx  # right-hand normal
            start_dir = end_dir = (tx, ty)
            n = max(1, round(length / spacing))
            s = (np.arange(n) + 0.5) / n
            px = x0 + s * (x1 - x0) + offset * nx
            py = y0 + s * (y1 - y0) + offset * ny
            piece_pts = np.column_stack([px, py])
            piece_nrm = np.tile([nx, ny], (n, 1))
            vertex = (x0, y0)
        else:
            (cx, cy), radius, a0, sweep = data
            sgn = 1.0 if sweep > 0 else -1.0
            # travelling counter-clockwise, the right-hand normal points away from the centre
            r_off = radius + sgn * offset
            length = abs(sweep) * max(r_off, 0.0)
            n = max(1, round(length / spacing)) if length > 0 else 0
            s = (np.arange(n) + 0.5) / max(n, 1)
            ang = a0 + s * sweep
            ex, ey = np.cos(ang), np.sin(ang)
            piece_pts = np.column_stack([cx + r_off * ex, cy + r_off * ey])
            piece_nrm = np.column_stack([sgn * ex, sgn * ey])
            start_dir = (-sgn * math.sin(a0), sgn * math.cos(a0))
            end_dir = (-sgn * math.sin(a0 + sweep), sgn * math.cos(a0 + sweep))
            vertex = (cx + radius * math.cos(a0), cy + radius * math.sin(a0))
        if prev_dir is not None and offset != 0.0:
            pts_c, nrm_c = _corner_fill(vertex, prev_dir, start_dir, offset, spacing)
            pts.append(pts_c)
            nrm.append(nrm_c)
        pts.append(piece_pts)
        nrm.append(piece_nrm)
        prev_dir = end_dir
    if not pts:
        return np.zeros((0, 2)), np.zeros((0, 2))
    return np.vstack(pts), np.vstack(nrm)


def _corner_fill(vertex, d_in, d_out, offset, spacing):
    """Arc of radius |offset| about a vertex, between the offset normals of the two pieces, on
    the side where the offset curve opens a gap (convex towards the offset)."""
    n_in = np.array([d_in[1], -d_in[0]]) * math.copysign(1.0, offset)
    n_out = np.array([d_out[1], -d_out[0]]) * math.copysign(1.0, offset)
    a_in, a_out = math.atan2(n_in[1], n_in[0]), math.atan2(n_out[1], n_out[0])
    turn = (a_out - a_in + math.pi) % (2 * math.pi) - math.pi
    cross = d_in[0] * d_out[1] - d_in[1] * d_out[0]
    # a gap opens when the path turns away from the offset side
    opens = (cross > 0 and offset > 0) or (cross < 0 and offset < 0)
    if not opens or abs(turn) < 1e-9:
        return np.zeros((0, 2)), np.zeros((0, 2))
    r = abs(offset)
    n = max(1, round(abs(turn) * r / spacing))
    ang = a_in + (np.arange(n) + 0.5) / n * turn
    ex, ey = np.cos(ang), np.sin(ang)
    pts = np.column_stack([vertex[0] + r * ex, vertex[1] + r * ey])
    sgn = math.copysign(1.0, offset)
    return pts, np.column_stack([sgn * ex, sgn * ey])


def wall_layer_offsets(side: Side, layers: int, spacing: float) -> list[float]:
    """Offsets (to the path's right) of the centre lines of ``layers`` particle layers."""
    if side is Side.right:
        return [(k + 0.5) * spacing for k in range(layers)]
    if side is Side.left:
        return [-(k + 0.5) * spacing for k in range(layers)]
    return [(k - (layers - 1) / 2) * spacing for k in range(layers)]


def dedupe(points: np.ndarray, min_distance: float) -> np.ndarray:
    """Indices of points to keep so that no two kept points are closer than min_distance: in
    index order, a point is kept unless an earlier kept point is closer. Only the points that
    have a closer earlier neighbour (where walls meet) are visited one by one; the pairs come
    from a k-d tree, so the tens of thousands of points of a fine wall cost milliseconds."""
    from scipy.spatial import cKDTree
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    keep = np.ones(len(points), dtype=bool)
    pairs = cKDTree(points).query_pairs(min_distance, output_type="ndarray")
    if len(pairs):
        # query_pairs includes pairs at exactly min_distance; closer than it only
        d = points[pairs[:, 0]] - points[pairs[:, 1]]
        pairs = pairs[(d * d).sum(axis=1) < min_distance * min_distance]   # (i, j), i < j
        pairs = pairs[np.argsort(pairs[:, 1], kind="stable")]
        later, first = np.unique(pairs[:, 1], return_index=True)
        bounds = np.append(first, len(pairs))
        for k, i in enumerate(later):
            # every earlier point of i's pairs has been decided
            if keep[pairs[bounds[k]:bounds[k + 1], 0]].any():
                keep[i] = False
    return np.flatnonzero(keep)


def polygon_area(poly) -> float:
    p = np.asarray(poly, dtype=float)
    x, y = p[:, 0], p[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def points_in_polygon(points: np.ndarray, poly) -> np.ndarray:
    """Even-odd rule; points exactly on an edge may fall either way."""
    p = np.asarray(poly, dtype=float)
    x, y = points[:, 0], points[:, 1]
    inside = np.zeros(len(points), dtype=bool)
    n = len(p)
    for k in range(n):
        x0, y0 = p[k]
        x1, y1 = p[(k + 1) % n]
        crosses = (y0 > y) != (y1 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        inside ^= crosses & (x < xc)
    return inside


def distance_to_polygon_edges(points: np.ndarray, poly) -> np.ndarray:
    p = np.asarray(poly, dtype=float)
    best = np.full(len(points), np.inf)
    for k in range(len(p)):
        a, b = p[k], p[(k + 1) % len(p)]
        best = np.minimum(best, _dist_to_segment(points, a, b))
    return best


def _dist_to_segment(points, a, b):
    ab = b - a
    denom = float(ab @ ab)
    t = np.zeros(len(points)) if denom == 0 else np.clip(((points - a) @ ab) / denom, 0.0, 1.0)
    proj = a + t[:, None] * ab
    return np.hypot(points[:, 0] - proj[:, 0], points[:, 1] - proj[:, 1])


# ----------------------------------------------------------------------------------------------
# structures that expand into walls, and water regions cut by them
# ----------------------------------------------------------------------------------------------
def baffle_walls(baffle) -> tuple[Wall, ...]:
    """The plate pieces of a baffle between its open holes, bottom to top (thin walls)."""
    from .model import LineTo
    edges = [baffle.bottom]
    for lo, hi in baffle.holes():
        edges += [lo, hi]
    edges.append(baffle.top)
    walls = []
    for k in range(0, len(edges), 2):
        lo, hi = edges[k], edges[k + 1]
        if hi - lo > 1e-9:
            walls.append(Wall(name=f"{baffle.name}_{len(walls)}", start=(baffle.x, lo),
                              segments=(LineTo(to=(baffle.x, hi)),), side=Side.both,
                              thickness=baffle.thickness))
    return tuple(walls)


def gate_wall(gate) -> Wall:
    """The skin plate of a radial gate: an arc about the trunnion from the lip up to ``top``."""
    from .model import ArcTo
    tx, ty = gate.trunnion
    dy = gate.top - ty
    top = (tx - math.sqrt(gate.radius**2 - dy**2), gate.top)
    # the lip lies below the trunnion and upstream of it: travelling up the upstream face of the
    # circle is clockwise about the trunnion
    return Wall(name=gate.name, start=gate.lip, segments=(ArcTo(to=top, center=(tx, ty), clockwise=True),),
                side=Side.both, thickness=gate.thickness)


def all_walls(geometry) -> tuple[Wall, ...]:
    """Every wall of the scene: the listed walls, then the baffles' plates and the gates' skin
    plates. Solvers, the mesher and the samplers read walls through this function only."""
    out = list(geometry.walls)
    for b in geometry.baffles:
        out.extend(baffle_walls(b))
    for g in geometry.radial_gates:
        out.append(gate_wall(g))
    return tuple(out)


def water_polygon(geometry, region, spacing: float = 0.01) -> tuple[tuple[float, float], ...]:
    """The region's polygon, less the trunnion-side disk of each gate in ``region.cut_by`` (arcs
    as chords at most ``spacing`` apart: the area error is below 1e-6 of the region's).
    Without ``cut_by`` it is ``region.polygon`` itself."""
    if not region.cut_by:
        return tuple(tuple(map(float, p)) for p in region.polygon)
    import shapely
    from shapely.geometry import Polygon
    gates = {g.name: g for g in geometry.radial_gates}
    shape = Polygon(region.polygon)
    for name in region.cut_by:
        g = gates[name]
        n = max(64, math.ceil(2 * math.pi * g.radius / spacing))
        ang = 2 * math.pi * np.arange(n) / n
        tx, ty = g.trunnion
        disk = Polygon(np.column_stack([tx + g.radius * np.cos(ang), ty + g.radius * np.sin(ang)]))
        shape = shape.difference(disk)
    if shape.geom_type == "MultiPolygon":
        shape = max(shape.geoms, key=lambda s: s.area)
    shape = shapely.normalize(shape)
    return tuple((float(x), float(y)) for x, y in list(shape.exterior.coords)[:-1])


SENSOR_POINTS = 9   # points along a sensor's face: its mean is their mean (midpoint rule)


def nearest_wall_point(geometry, point, spacing: float) -> tuple[float, Wall | None, np.ndarray, float]:
    """(distance, wall, the wall's polyline (:func:`path_polyline`, arcs at ``spacing``), the
    arc length along it of the foot of ``point``) for the wall path nearest ``point``."""
    p = np.asarray(point, float)
    best = (math.inf, None, np.zeros((0, 2)), 0.0)
    for wall in all_walls(geometry):
        line = path_polyline(wall, spacing)
        a, b = line[:-1], line[1:]
        ab = b - a
        length = np.hypot(ab[:, 0], ab[:, 1])
        u = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(length**2, 1e-300), 0.0, 1.0)
        foot = a + u[:, None] * ab
        d = np.hypot(foot[:, 0] - p[0], foot[:, 1] - p[1])
        k = int(np.argmin(d))
        if d[k] < best[0]:
            s0 = float(np.sum(length[:k]) + u[k] * length[k])
            best = (float(d[k]), wall, line, s0)
    return best


def sensor_face(geometry, sensor) -> tuple[np.ndarray, np.ndarray]:
    """The points of a sensor's face and its unit normal into the water: SENSOR_POINTS points
    along the wall's path, equally spaced over ``sensor.diameter`` about the foot of
    ``sensor.point`` on the nearest path (mid-spaced, so the face's mean is their mean), and the
    normal away from the wall's solid side at the foot (``sensor.normal`` on a plate, side =
    both). Both solvers sample these points (compare.sensors); the scene validator checks that
    the point lies on a wall."""
    _d, wall, line, s0 = nearest_wall_point(geometry, sensor.point, sensor.diameter / (4 * SENSOR_POINTS))
    seg = np.hypot(*np.diff(line, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    want = s0 + ((np.arange(SENSOR_POINTS) + 0.5) / SENSOR_POINTS - 0.5) * sensor.diameter
    face = np.column_stack([np.interp(want, s, line[:, 0]), np.interp(want, s, line[:, 1])])
    if sensor.normal is not None:
        n = np.asarray(sensor.normal, float)
    else:
        k = int(np.clip(np.searchsorted(s, s0) - 1, 0, len(seg) - 1))
        tx, ty = (line[k + 1] - line[k]) / seg[k]
        right = np.array([ty, -tx])          # the right-hand normal of the direction of travel
        n = -right if wall.side is Side.right else right
    return face, n / np.hypot(*n)
