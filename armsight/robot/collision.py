"""Whether an arm pose hits the table, the base or the arm itself: boxes of the links from forward kinematics.

The arm's solid parts are boxes placed by the joint angles (the simulator's collision geoms are built from the
same sizes, :data:`SHAPES`): the upper arm, the elbow servo, the forearm, the wrist servo, the hand (wrist to the
gripper mount), the palm, the fingers (one box around both, open) and the camera housing. The checks, in the
order a reason is given:

- the base: a part other than the upper arm (which the shoulder joins to it) inside the base plate or the
  yaw column (vertical cylinders around the base axis);
- the table: the lowest corner of any part below the table plane;
- itself: the pairs the arm can fold into, the gripper, palm, hand and camera housing against the upper arm and
  the gripper, palm and camera housing against the forearm (parts a joint joins never count).

Parts are tested against the cylinders and each other as capsules (segments along a box's long axis, the
radius of its cross-section's corner), which errs on the side of a near miss being a collision. A held block is
not a part: between the fingers it is the grasp, not a collision.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from armsight.robot.kinematics import fk_T_world_tool
from armsight.robot.profile import RobotProfile

REASON_HITS_TABLE = "the arm would hit the table"
REASON_HITS_BASE = "the arm would hit its base"
REASON_HITS_ITSELF = "the arm would hit itself"


@dataclass(frozen=True)
class ArmShapes:
    """Sizes (metres, half extents) of the arm's solid parts; the simulator's collision geoms use them."""

    base_radius: float = 0.055  # the base plate, from the table up to base_plate_height
    base_plate_height: float = 0.024
    column_radius: float = 0.04  # the yaw column above the plate, up to the shoulder servo
    shoulder_servo_half: tuple[float, float, float] = (0.022, 0.03, 0.02)
    upper_half: tuple[float, float] = (0.012, 0.018)  # (across the arm's plane, in it) around the link
    fore_half: tuple[float, float] = (0.011, 0.015)
    elbow_servo: tuple[float, float] = (0.02, 0.026)  # radius, half length along the joint axis
    wrist_servo: tuple[float, float] = (0.018, 0.024)
    hand_half: tuple[float, float] = (0.016, 0.016)
    palm_half: tuple[float, float, float] = (0.012, 0.036, 0.012)  # tool frame
    finger_half_width: float = 0.011  # along the tool's z axis
    finger_span: float = 0.036  # half the open fingers' extent along the tool's y axis
    housing_half: tuple[float, float, float] = (0.012, 0.03, 0.01)  # tool frame
    housing_offset: tuple[float, float, float] = (-0.014, 0.0, 0.004)  # from the camera's origin, tool frame


SHAPES = ArmShapes()

# Points per metre of a part's axis where it is tested against a cylinder or another part (5 mm apart).
_SAMPLES_PER_M = 200.0


@dataclass(frozen=True)
class Part:
    """Boxes of one part over a batch of poses: centres (N, 3), axes as columns of R (N, 3, 3), and the half
    extents (3,) along them (the same for every pose)."""

    name: str
    centre: np.ndarray
    R: np.ndarray
    half: np.ndarray

    def lowest_z(self) -> np.ndarray:
        return self.centre[:, 2] - np.abs(self.R[:, 2, :]) @ self.half

    def capsule(self) -> tuple[np.ndarray, np.ndarray, float]:
        """The segments (N, 3) x 2 along the box's longest axis and the radius of the cross-section's corner."""
        k = int(np.argmax(self.half))
        others = [i for i in range(3) if i != k]
        a = self.R[:, :, k] * self.half[k]
        return self.centre - a, self.centre + a, float(math.hypot(*self.half[others]))

    def samples(self) -> tuple[np.ndarray, float]:
        """Points (N, n, 3) along the capsule's segment, at most 5 mm apart, and its radius."""
        p, q, r = self.capsule()
        n = max(2, int(math.ceil(2.0 * float(np.max(self.half)) * _SAMPLES_PER_M)) + 1)
        t = np.linspace(0.0, 1.0, n)[None, :, None]
        return p[:, None, :] + t * (q - p)[:, None, :], r


def _frames(yaw: np.ndarray, elevation: np.ndarray) -> np.ndarray:
    """Axes (N, 3, 3) of a link in the arm's plane: x along the link, y the joint axis, z completing them."""
    cy, sy, ce, se = np.cos(yaw), np.sin(yaw), np.cos(elevation), np.sin(elevation)
    R = np.empty(yaw.shape + (3, 3))
    R[:, :, 0] = np.stack([ce * cy, ce * sy, se], axis=-1)
    R[:, :, 1] = np.stack([-sy, cy, np.zeros_like(sy)], axis=-1)
    R[:, :, 2] = np.cross(R[:, :, 0], R[:, :, 1])
    return R


def arm_parts(angles_deg, profile: RobotProfile, shapes: ArmShapes = SHAPES) -> dict[str, Part]:
    """The arm's solid parts at joint angles (N, 5) in degrees (kinematic convention), by name."""
    a = np.asarray(angles_deg, dtype=float).reshape(-1, 5)
    t1, t2, t3, t4 = (np.radians(a[:, i]) for i in range(4))
    L = profile.links
    a2, a3 = -t2, -(t2 + t3)
    shoulder = np.array([0.0, 0.0, L.base_height])
    R_up, R_fore = _frames(t1, a2), _frames(t1, a3)
    elbow = shoulder + L.link1 * R_up[:, :, 0]
    wrist = elbow + L.link2 * R_fore[:, :, 0]
    mount = L.tool_length - L.tool
    T = fk_T_world_tool(a, profile)
    R_tool, tool = T[:, :3, :3], T[:, :3, 3]
    s = shapes

    def in_tool(name: str, centre_tool, half) -> Part:
        return Part(name, tool + R_tool @ np.asarray(centre_tool, dtype=float), R_tool, np.asarray(half, float))

    def servo(r_len: tuple[float, float]) -> np.ndarray:
        return np.array([r_len[0], r_len[1], r_len[0]])

    fingers_len = L.tool - 2 * s.palm_half[0]  # from the palm's front face to the finger tips
    cam = np.asarray(profile.T_tool_cam, dtype=float)[:3, 3]
    parts = [
        Part("upper arm", shoulder + 0.5 * L.link1 * R_up[:, :, 0], R_up, np.array([L.link1 / 2, *s.upper_half])),
        Part("elbow servo", elbow, R_up, servo(s.elbow_servo)),
        Part("forearm", elbow + 0.5 * L.link2 * R_fore[:, :, 0], R_fore, np.array([L.link2 / 2, *s.fore_half])),
        Part("wrist servo", wrist, R_fore, servo(s.wrist_servo)),
        Part("hand", wrist + 0.5 * mount * R_tool[:, :, 0], R_tool, np.array([mount / 2, *s.hand_half])),
        in_tool("palm", (-L.tool + s.palm_half[0], 0.0, 0.0), s.palm_half),
        in_tool("gripper", (-fingers_len / 2, 0.0, 0.0), (fingers_len / 2, s.finger_span, s.finger_half_width)),
        in_tool("camera housing", cam + np.asarray(s.housing_offset), s.housing_half),
    ]
    return {p.name: p for p in parts}


# Parts tested against the base and against each other; a joint joins every pair left out.
AGAINST_BASE_PLATE = ("upper arm", "elbow servo", "forearm", "wrist servo", "hand", "palm", "gripper",
                      "camera housing")
AGAINST_COLUMN = ("forearm", "wrist servo", "hand", "palm", "gripper", "camera housing")
SELF_PAIRS = (("gripper", "upper arm"), ("palm", "upper arm"), ("hand", "upper arm"),
              ("camera housing", "upper arm"), ("gripper", "forearm"), ("palm", "forearm"),
              ("camera housing", "forearm"), ("gripper", "elbow servo"), ("camera housing", "elbow servo"))

NONE, HITS_BASE, HITS_TABLE, HITS_ITSELF = 0, 1, 2, 3
REASONS = {HITS_BASE: REASON_HITS_BASE, HITS_TABLE: REASON_HITS_TABLE, HITS_ITSELF: REASON_HITS_ITSELF}


def _in_cylinder(points: np.ndarray, radius: float, z0: float, z1: float, r: float) -> np.ndarray:
    """(N,): whether any ball (points (N, n, 3), radius r) reaches into the vertical cylinder around z."""
    dr = np.maximum(np.hypot(points[..., 0], points[..., 1]) - radius, 0.0)
    dz = np.maximum(np.maximum(z0 - points[..., 2], points[..., 2] - z1), 0.0)
    return np.any(dr * dr + dz * dz < r * r, axis=-1)


def _segment_distance(points: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(N, n): distances of points (N, n, 3) to the segments p-q (N, 3)."""
    d = q - p
    dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-18)
    t = np.clip(np.einsum("inj,ij->in", points - p[:, None, :], d) / dd[:, None], 0.0, 1.0)
    return np.linalg.norm(points - (p[:, None, :] + t[..., None] * d[:, None, :]), axis=-1)


def collision_codes(angles_deg, profile: RobotProfile, table_z: float = 0.0,
                    shapes: ArmShapes = SHAPES) -> np.ndarray:
    """For joint angles (..., 5): NONE, or the first collision of HITS_BASE, HITS_TABLE, HITS_ITSELF."""
    a = np.asarray(angles_deg, dtype=float)
    lead = a.shape[:-1]
    parts = arm_parts(a, profile, shapes)
    n = int(np.prod(lead, dtype=int))
    base = np.zeros(n, dtype=bool)
    top = profile.links.base_height - shapes.shoulder_servo_half[2]
    for name in AGAINST_BASE_PLATE:
        pts, r = parts[name].samples()
        base |= _in_cylinder(pts, shapes.base_radius, table_z, table_z + shapes.base_plate_height, r)
        if name in AGAINST_COLUMN:
            base |= _in_cylinder(pts, shapes.column_radius, table_z, top, r)
    table = np.min([p.lowest_z() for p in parts.values()], axis=0) < table_z
    itself = np.zeros(n, dtype=bool)
    for pa, pb in SELF_PAIRS:
        pts, ra = parts[pa].samples()
        p, q, rb = parts[pb].capsule()
        itself |= np.any(_segment_distance(pts, p, q) < ra + rb, axis=-1)
    codes = np.where(base, HITS_BASE, np.where(table, HITS_TABLE, np.where(itself, HITS_ITSELF, NONE)))
    return codes.reshape(lead)


def collision_reason(angles_deg, profile: RobotProfile, table_z: float = 0.0,
                     shapes: ArmShapes = SHAPES) -> str | None:
    """Why the arm at ``angles_deg`` (5,) would collide (base, table, itself), or None when it is clear."""
    code = int(collision_codes(np.asarray(angles_deg, dtype=float)[None, :], profile, table_z, shapes)[0])
    return REASONS.get(code)


# ---- a cheap sufficient test for the pose-target search -------------------------------------------------
#
# The search asks about one or two poses at a time, where collision_codes' numpy calls cost far more than the
# geometry. The test below answers in plain floats whether the checks above cannot fire: each part's capsule
# projected onto the arm's vertical plane (projection never brings points closer, and a point's distance from
# the base axis is at least its in-plane one), and each box's lowest corner exactly. It may say False for a
# clear pose (the caller then runs collision_codes), never True for one collision_codes would flag.
#
# The search's poses at one pitch share the tool (its point is the target, its axes the pitch and the roll) and
# differ in the elbow only, so the test takes the tool once and the elbow branches after it. Each group of tests
# is first tried on bounds that hold for the whole group (see _compile_check), part by part only when those do
# not settle it.

_MARGIN = 1e-9  # metres: rounding between the two computations is some 1e-16


@dataclass(frozen=True)
class _PartSpec:
    name: str
    frame: int  # 0 upper arm's link frame, 1 the forearm's, 2 the tool frame
    anchor: int  # 0 shoulder, 1 elbow, 2 wrist, 3 tool point
    offset: tuple[float, float, float]  # centre from the anchor along the frame's axes
    half: tuple[float, float, float]
    k: int  # the capsule's axis (the longest half extent, first on ties, as Part.capsule)
    radius: float
    plate: bool
    column: bool

    @property
    def shared(self) -> bool:
        """Placed by the tool alone (the same for every elbow branch at one pitch and roll)."""
        return self.frame == 2 and self.anchor != 1


PlaneCheck = Callable[[float, float, float, float, float, tuple[tuple[float, float], ...], float], bool]


@dataclass(frozen=True)
class _BoundsModel:
    parts: tuple[_PartSpec, ...]
    pairs: tuple[tuple[int, int], ...]
    base_height: float
    link1: float
    link2: float
    tool_length: float
    plate_radius: float
    plate_top: float
    column_radius: float
    column_top: float
    check: PlaneCheck | None = None  # see _compile_check


_BOUNDS: dict[tuple[int, int], tuple[RobotProfile, ArmShapes, _BoundsModel]] = {}


def _bounds_model(profile: RobotProfile, shapes: ArmShapes) -> _BoundsModel:
    hit = _BOUNDS.get((id(profile), id(shapes)))
    if hit is not None and hit[0] is profile and hit[1] is shapes:
        return hit[2]
    L, s = profile.links, shapes
    mount = L.tool_length - L.tool
    fingers_len = L.tool - 2 * s.palm_half[0]
    cam = np.asarray(profile.T_tool_cam, dtype=float)[:3, 3] + np.asarray(s.housing_offset, dtype=float)
    servo = (lambda rl: (rl[0], rl[1], rl[0]))  # noqa: E731 (as arm_parts' servo())
    rows = [  # as arm_parts: name, frame, anchor, centre offset, half extents
        ("upper arm", 0, 0, (0.5 * L.link1, 0.0, 0.0), (L.link1 / 2, *s.upper_half)),
        ("elbow servo", 0, 1, (0.0, 0.0, 0.0), servo(s.elbow_servo)),
        ("forearm", 1, 1, (0.5 * L.link2, 0.0, 0.0), (L.link2 / 2, *s.fore_half)),
        ("wrist servo", 1, 2, (0.0, 0.0, 0.0), servo(s.wrist_servo)),
        ("hand", 2, 2, (0.5 * mount, 0.0, 0.0), (mount / 2, *s.hand_half)),
        ("palm", 2, 3, (-L.tool + s.palm_half[0], 0.0, 0.0), tuple(s.palm_half)),
        ("gripper", 2, 3, (-fingers_len / 2, 0.0, 0.0), (fingers_len / 2, s.finger_span, s.finger_half_width)),
        ("camera housing", 2, 3, tuple(float(v) for v in cam), tuple(s.housing_half)),
    ]
    specs = []
    for name, frame, anchor, off, half in rows:
        h = np.asarray(half, dtype=float)
        k = int(np.argmax(h))
        others = [i for i in range(3) if i != k]
        specs.append(_PartSpec(name, frame, anchor, tuple(float(v) for v in off), tuple(float(v) for v in h), k,
                               float(math.hypot(*h[others])), name in AGAINST_BASE_PLATE, name in AGAINST_COLUMN))
    names = [p.name for p in specs]
    pairs = tuple((names.index(a), names.index(b)) for a, b in SELF_PAIRS)
    model = _BoundsModel(tuple(specs), pairs, L.base_height, L.link1, L.link2, L.tool_length, s.base_radius,
                         s.base_plate_height, s.column_radius, L.base_height - s.shoulder_servo_half[2])
    model = replace(model, check=_compile_check(model))
    _BOUNDS[(id(profile), id(shapes))] = (profile, shapes, model)
    return model


def _segments_apart(a: tuple[float, float, float, float], b: tuple[float, float, float, float],
                    gap: float) -> bool:
    """Whether two plane segments (x0, z0, x1, z1) are at least ``gap`` apart."""
    ax, az, bx, bz = a
    cx, cz, dx, dz = b
    ux, uz, vx, vz = bx - ax, bz - az, dx - cx, dz - cz
    # crossing segments touch
    d1 = ux * (cz - az) - uz * (cx - ax)
    d2 = ux * (dz - az) - uz * (dx - ax)
    d3 = vx * (az - cz) - vz * (ax - cx)
    d4 = vx * (bz - cz) - vz * (bx - cx)
    if ((d1 > 0) != (d2 > 0)) and ((d3 > 0) != (d4 > 0)):
        return False
    g2 = gap * gap
    for px, pz, sx, sz, wx, wz in ((cx, cz, ax, az, ux, uz), (dx, dz, ax, az, ux, uz),
                                   (ax, az, cx, cz, vx, vz), (bx, bz, cx, cz, vx, vz)):
        ww = wx * wx + wz * wz
        t = ((px - sx) * wx + (pz - sz) * wz) / ww if ww > 0.0 else 0.0
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        ex, ez = px - sx - t * wx, pz - sz - t * wz
        if ex * ex + ez * ez < g2:
            return False
    return True


def plane_check(profile: RobotProfile, shapes: ArmShapes = SHAPES) -> PlaneCheck:
    """The sufficient test as ``check(r, z, cp, sp, roll, arms, table_z)``: the tool point at signed reach ``r``
    and height ``z`` in the arm's plane, the cosine and sine of the tool's pitch, its roll (radians), and for
    each elbow branch to test ``(a2, a3)``, the elevations (radians) of the upper arm and the forearm. True only
    when every branch is clear for :func:`collision_codes`."""
    return _bounds_model(profile, shapes).check


def surely_clear(angles_deg, profile: RobotProfile, table_z: float = 0.0, shapes: ArmShapes = SHAPES) -> bool:
    """True only when :func:`collision_codes` gives NONE for the pose (5,) in degrees; False when it might not."""
    m = _bounds_model(profile, shapes)
    d1, d2, d3 = float(angles_deg[1]), float(angles_deg[2]), float(angles_deg[3])
    a2, a3 = -math.radians(d1), -(math.radians(d1) + math.radians(d2))
    pitch = math.radians(90.0 + d1 + d2 + d3)
    r = m.link1 * math.cos(a2) + m.link2 * math.cos(a3) + m.tool_length * math.cos(pitch)
    z = m.base_height + m.link1 * math.sin(a2) + m.link2 * math.sin(a3) - m.tool_length * math.sin(pitch)
    return m.check(r, z, math.cos(pitch), math.sin(pitch), math.radians(float(angles_deg[4])), ((a2, a3),),
                   float(table_z))


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _compile_check(m: _BoundsModel) -> PlaneCheck:
    """The test for one arm as straight-line code with the arm's numbers written in: the search calls it once per
    target, where a loop over the parts would cost several times the arithmetic.

    The tool's parts are boxes in the tool's own plane coordinates (``a`` along the approach from the tool point,
    ``b`` across it), fixed but for the roll; the links are placed by their elevations. Each group of tests is
    first tried on bounds that hold for the whole group (the tool's parts against the base; the tool's parts
    that can meet the upper arm, the forearm or the elbow servo, as one box each), and part by part only when the
    bounds do not settle it."""
    def num(v: float) -> str:
        return repr(float(v))

    # in-plane (along the reach, up) components of each frame's axes (None: across the plane), and the absolute
    # z components (None: zero), as expressions of the variables set below
    axes = {0: (("ca2", "sa2"), None, ("-sa2", "ca2")), 1: (("ca3", "sa3"), None, ("-sa3", "ca3")),
            2: (("cp", "-sp"), ("yx", "yz"), ("zx", "zz"))}
    absz = {0: ("qs2", None, "qc2"), 1: ("qs3", None, "qc3"), 2: ("qp", "qy", "qz")}
    anchors = [("0.0", num(m.base_height)), ("ex", "ez"), ("wx", "wz"), ("r", "z")]

    def place(n: int, p: _PartSpec, ind: str, table: bool = True, base: bool = True) -> list[str]:
        """The part's centre, its lowest corner against the table, its capsule's plane segment
        (x0_n, z0_n)-(x1_n, z1_n), and the base plate and column."""
        ax, az = anchors[p.anchor]
        ex_ = [f"{num(o)} * {a[0]}" for o, a in zip(p.offset, axes[p.frame], strict=True) if o != 0.0 and a]
        ez_ = [f"{num(o)} * {a[1]}" for o, a in zip(p.offset, axes[p.frame], strict=True) if o != 0.0 and a]
        low = [f"{q} * {num(h)}" for q, h in zip(absz[p.frame], p.half, strict=True) if q and h != 0.0]
        out = [f"cx{n} = {' + '.join([ax] + ex_)}", f"cz{n} = {' + '.join([az] + ez_)}"]
        if table:
            out += [f"if {' - '.join([f'cz{n}'] + low)} < floor:", "    return False"]
        if not base:
            return [ind + line for line in out]
        a = axes[p.frame][p.k]
        if a is None:  # the capsule's axis is across the plane: a point there
            out += [f"x0{n} = x1{n} = cx{n}", f"z0{n} = z1{n} = cz{n}"]
        else:
            hk = num(p.half[p.k])
            out += [f"kx, kz = {hk} * {a[0]}, {hk} * {a[1]}",
                    f"x0{n}, z0{n}, x1{n}, z1{n} = cx{n} - kx, cz{n} - kz, cx{n} + kx, cz{n} + kz"]
        for on, radius, top in ((p.plate, m.plate_radius, f"plate_z + {num(p.radius)}"),
                                (p.column, m.column_radius, num(m.column_top + p.radius))):
            if on:  # inside the cylinder's reach sideways (either way) and below its top
                rr = num(radius + p.radius + _MARGIN)
                out += [f"if (x0{n} < {rr} or x1{n} < {rr}) and (x0{n} > -{rr} or x1{n} > -{rr}) "
                        f"and (z0{n} < {top} or z1{n} < {top}):", "    return False"]
        return [ind + line for line in out]

    shared = [n for n, p in enumerate(m.parts) if p.shared]
    branch = [n for n, p in enumerate(m.parts) if not p.shared]
    lt = m.tool_length

    # the tool's parts in tool plane coordinates: centre (a_c constant, b_c an expression of the roll) and the
    # segment's half extents (da constant, db an expression)
    def tool_box(p: _PartSpec) -> tuple[float, str, float, str]:
        a_c = p.offset[0] - (lt if p.anchor == 2 else 0.0)
        b_c = " + ".join([f"{num(o)} * {v}" for o, v in ((p.offset[1], "sr"), (p.offset[2], "cr")) if o != 0.0]
                         ) or "0.0"
        da = p.half[0] if p.k == 0 else 0.0
        db = {0: "0.0", 1: f"{num(p.half[1])} * asr", 2: f"{num(p.half[2])} * acr"}[p.k]
        return a_c, b_c, da, db

    def box(members: list[tuple[int, float]], name: str) -> tuple[float, float, list[str]]:
        """The a range (constants) and the b range (lines setting {name}_lo, {name}_hi) of the parts ``members``
        (index, inflation) as one box."""
        a_lo = min(tool_box(m.parts[n])[0] - tool_box(m.parts[n])[2] - g for n, g in members)
        a_hi = max(tool_box(m.parts[n])[0] + tool_box(m.parts[n])[2] + g for n, g in members)
        los, his = [], []
        for n, g in members:
            _, b_c, _, db = tool_box(m.parts[n])
            los.append(f"{b_c} - {db} - {num(g)}")
            his.append(f"{b_c} + {db} + {num(g)}")
        lines = [f"{name}_lo = {los[0]}" if len(los) == 1 else f"{name}_lo = min({', '.join(los)})",
                 f"{name}_hi = {his[0]}" if len(his) == 1 else f"{name}_hi = max({', '.join(his)})"]
        return a_lo, a_hi, lines

    def tool_segment(n: int) -> str:
        a_c, b_c, da, db = tool_box(m.parts[n])
        k = m.parts[n].k
        if k == 0:
            return f"({num(a_c - da)}, {b_c}, {num(a_c + da)}, {b_c})"
        hv = f"{num(m.parts[n].half[k])} * {'sr' if k == 1 else 'cr'}"
        return f"({num(a_c)}, {b_c} - {hv}, {num(a_c)}, {b_c} + {hv})"

    def tool_ends(n: int) -> tuple[str, str, str, str]:
        """The part's segment ends (a0, b0, a1, b1) in tool plane coordinates: numbers, or names set per roll."""
        a_c, b_c, da, _ = tool_box(m.parts[n])
        k = m.parts[n].k
        if k == 0:
            b = b_c if _is_number(b_c) else f"tb{n}"
            return num(a_c - da), b, num(a_c + da), b
        return num(a_c), f"tb{n}_0", num(a_c), f"tb{n}_1"

    def tool_end_lines(n: int) -> list[str]:
        """roll_boxes' lines setting the names of tool_ends."""
        a_c, b_c, _, _ = tool_box(m.parts[n])
        k = m.parts[n].k
        if k == 0:
            return [] if _is_number(b_c) else [f"    tb{n} = {b_c}"]
        hv = f"{num(m.parts[n].half[k])} * {'sr' if k == 1 else 'cr'}"
        return [f"    tb{n}_0, tb{n}_1 = {b_c} - {hv}, {b_c} + {hv}"]

    src = ["def check(r, z, cp, sp, roll, arms, table_z):",
           "    boxes = per_roll.get(roll)",
           "    if boxes is None:",
           "        if len(per_roll) >= 64:",
           "            per_roll.clear()",
           "        boxes = per_roll[roll] = (cos(roll), sin(roll), *roll_boxes(sin(roll), cos(roll)))",
           "    cr, sr, ROLL_NAMES = boxes",
           "    qp, acp = abs(sp), abs(cp)",
           f"    wx, wz = r - {num(lt)} * cp, z + {num(lt)} * sp",
           f"    floor = table_z + {num(_MARGIN)}",
           f"    plate_z = table_z + {num(m.plate_top)}"]
    tool_axes = "yx, yz, zx, zz = sp * sr, cp * sr, sp * cr, cp * cr"  # the tool's y and z axes in the plane
    roll_src, roll_names = [], []  # the boxes' b ranges, worked out once per roll
    # the tool's parts against the table: the lowest corner (z - a sp + b cp there) of one box holding every part
    # (the a range a constant, the b range per roll: the centre o1 sr + o2 cr, the extent h1 |sr| + h2 |cr|),
    # each part's lowest corner exactly when that is too low
    if shared:
        ua_lo = min(tool_box(m.parts[n])[0] - m.parts[n].half[0] for n in shared)
        ua_hi = max(tool_box(m.parts[n])[0] + m.parts[n].half[0] for n in shared)

        def b_range(p: _PartSpec, sign: str) -> str:
            centre = [f"{num(o)} * {v}" for o, v in ((p.offset[1], "sr"), (p.offset[2], "cr")) if o != 0.0]
            return f"{' + '.join(centre) or '0.0'} {sign} ({num(p.half[1])} * asr + {num(p.half[2])} * acr)"
        roll_src += [f"    ub_lo = min({', '.join(b_range(m.parts[n], '-') for n in shared)})",
                     f"    ub_hi = max({', '.join(b_range(m.parts[n], '+') for n in shared)})",
                     "    ub_c, ub_h = 0.5 * (ub_lo + ub_hi), 0.5 * (ub_hi - ub_lo)"]
        roll_names += ["ub_c", "ub_h"]
        src += [f"    if z - {num(0.5 * (ua_lo + ua_hi))} * sp - {num(0.5 * (ua_hi - ua_lo))} * qp + ub_c * cp "
                f"- ub_h * acp < floor:", f"        {tool_axes}", "        qy, qz = abs(yz), abs(zz)"]
    for n in shared:
        p = m.parts[n]
        a_c, b_c, _, _ = tool_box(p)
        terms = [f"{num(-a_c)} * sp"] + [f"{num(o)} * {v}" for o, v in ((p.offset[1], "yz"), (p.offset[2], "zz"))
                                         if o != 0.0]
        terms += [f"- {q} * {num(h)}" for q, h in zip(("qp", "qy", "qz"), p.half, strict=True) if h != 0.0]
        src += [f"        if z + {' + '.join(terms[:1 + (p.offset[1] != 0.0) + (p.offset[2] != 0.0)])} "
                f"{' '.join(terms[1 + (p.offset[1] != 0.0) + (p.offset[2] != 0.0):])} < floor:",
                "            return False"]
    # ... and against the base, as one box inflated by each part's radius, part by part if that is not enough
    base_parts = [n for n in shared if m.parts[n].plate or m.parts[n].column]
    if base_parts:
        a_lo, a_hi, lines = box([(n, m.parts[n].radius + _MARGIN) for n in base_parts], "bb")
        roll_src += ["    " + line for line in lines] + ["    bc, bh = 0.5 * (bb_lo + bb_hi), 0.5 * (bb_hi - bb_lo)"]
        roll_names += ["bc", "bh"]
        ac, ah = 0.5 * (a_lo + a_hi), 0.5 * (a_hi - a_lo)
        src += [f"    xc, xh = r + {num(ac)} * cp + bc * sp, {num(ah)} * acp + bh * qp",
                f"    zlo = z - {num(ac)} * sp + bc * cp - {num(ah)} * qp - bh * acp"]
        conds = []
        if any(m.parts[n].plate for n in base_parts):
            rr = num(m.plate_radius + _MARGIN)
            conds.append(f"(xc - xh < {rr} and xc + xh > -{rr} and zlo < plate_z + {num(_MARGIN)})")
        if any(m.parts[n].column for n in base_parts):
            rr = num(m.column_radius + _MARGIN)
            conds.append(f"(xc - xh < {rr} and xc + xh > -{rr} and zlo < {num(m.column_top + _MARGIN)})")
        src += [f"    if {' or '.join(conds)}:", f"        {tool_axes}"]
        for n in base_parts:
            src += place(n, m.parts[n], "        ", table=False)
    # the groups of pairs, by the link they test the tool against
    groups: dict[int, list[tuple[int, float]]] = {}
    for i, j in m.pairs:
        if m.parts[i].shared == m.parts[j].shared:
            raise ValueError(f"collision pair {m.parts[i].name} / {m.parts[j].name}: one must be the tool's")
        if not m.parts[i].shared:
            i, j = j, i
        if m.parts[j].frame not in (0, 1):
            raise ValueError(f"collision pair {m.parts[i].name} / {m.parts[j].name}: the other must be a link's")
        groups.setdefault(j, []).append((i, m.parts[i].radius + m.parts[j].radius + _MARGIN))
    for n in sorted({i for j, members in groups.items() if j in (0, 2) for i, _ in members}):
        lines = tool_end_lines(n)
        roll_src += lines
        roll_names += [name.strip() for line in lines for name in line.split("=")[0].split(",")]
    boxes = {}
    for j, members in groups.items():
        a_lo, a_hi, lines = box(members, f"g{j}")
        boxes[j] = (a_lo, a_hi)
        roll_src += ["    " + line for line in lines]
        roll_names += [f"g{j}_lo", f"g{j}_hi"]
    src += [f"    sa, sb = -r * cp - ({num(m.base_height)} - z) * sp, -r * sp + ({num(m.base_height)} - z) * cp",
            "    for a2, a3 in arms:",
            "        ca2, sa2 = cos(a2), sin(a2)",
            f"        ex, ez = {num(m.link1)} * ca2, {num(m.base_height)} + {num(m.link1)} * sa2"]
    # the links' parts: coarse first (every end high enough for the table and the plate, the column's parts
    # beside it or above it), part by part otherwise
    ends_of = {}  # part -> anchors of its segment's ends, and its corner's drop below them
    for n in branch:
        p = m.parts[n]
        if axes[p.frame][p.k] is None and p.offset == (0.0, 0.0, 0.0):  # a servo: a point at its joint
            ends_of[n] = ((p.anchor,), math.hypot(p.half[0], p.half[2]))
        elif p.k == 0 and p.anchor in (0, 1) and p.offset == (p.half[0], 0.0, 0.0):  # a link, joint to joint
            ends_of[n] = ((p.anchor, p.anchor + 1), p.half[2])
    coarse = len(ends_of) == len(branch) and all(m.parts[n].plate for n in branch)
    if coarse:
        need = {0: 0.0, 1: 0.0, 2: 0.0}  # height above the plate's top each joint needs
        for n in branch:
            for a in ends_of[n][0]:
                need[a] = max(need[a], ends_of[n][1], m.parts[n].radius)
        col = [n for n in branch if m.parts[n].column]
        rho = max((m.parts[n].radius for n in col), default=0.0)
        col_ends = {a for n in col for a in ends_of[n][0]}
        if col_ends - {1, 2}:
            coarse = False
    if coarse:
        at = {0: num(m.base_height), 1: "ez", 2: "wz"}
        src.insert(len(src) - 4, f"    links_low = {at[0]} < plate_z + {num(need[0] + _MARGIN)} "
                                 f"or wz < plate_z + {num(need[2] + _MARGIN)}")
        rc, top = num(m.column_radius + rho + _MARGIN), num(m.column_top + rho + _MARGIN)
        if col:
            src.insert(len(src) - 4, f"    w_out, w_in, w_high = wx >= {rc}, wx <= -{rc}, wz >= {top}")
            beside = (f"not ((w_out and ex >= {rc}) or (w_in and ex <= -{rc}) or (w_high and ez >= {top}))"
                      if 1 in col_ends else "not (w_out or w_in or w_high)")
        else:
            beside = "False"
        src.append(f"        if links_low or ez < plate_z + {num(need[1] + _MARGIN)} or {beside}:")
        src.append("            ca3, sa3 = cos(a3), sin(a3)")  # the forearm's direction: only here
        src.append("            qs2, qc2, qs3, qc3 = abs(sa2), abs(ca2), abs(sa3), abs(ca3)")
        for n in branch:
            src += place(n, m.parts[n], "            ")
    else:
        src.append("        ca3, sa3 = cos(a3), sin(a3)")
        src.append("        qs2, qc2, qs3, qc3 = abs(sa2), abs(ca2), abs(sa3), abs(ca3)")
        for n in branch:
            src += place(n, m.parts[n], "        ")
    src.append("        ea, eb = (ex - r) * cp - (ez - z) * sp, (ex - r) * sp + (ez - z) * cp")
    for j, members in groups.items():
        p = m.parts[j]
        # the link's plane segment in tool coordinates: its ends among the shoulder, the elbow and the wrist
        ends = {0: ("sa", "sb"), 1: ("ea", "eb"), 2: (num(-lt), "0.0")}
        if axes[p.frame][p.k] is None:
            seg = (*ends[p.anchor], *ends[p.anchor])
        elif p.anchor in (0, 1) and p.k == 0 and p.offset == (p.half[0], 0.0, 0.0):
            seg = (*ends[p.anchor], *ends[p.anchor + 1])
        else:
            raise ValueError(f"collision pair with {p.name}: a link's segment must run joint to joint")
        a_lo, a_hi = boxes[j]
        s0a, s0b, s1a, s1b = seg
        # what the b range is known to hold whatever the roll: a member across the plane's middle (b = 0) keeps
        # g_lo at or below -g and g_hi at or above g
        lo_cap, hi_floor = math.inf, -math.inf
        for n, g in members:
            _, b_c, _, db = tool_box(m.parts[n])
            if _is_number(b_c) and db == "0.0":
                lo_cap, hi_floor = min(lo_cap, float(b_c) - g), max(hi_floor, float(b_c) + g)
        # both ends beyond one side of the box (an end that is a number is compared here, and against a b bound
        # when the bound's known range decides it)
        reject = []
        for e0, e1, beyond, bound, known in ((s0a, s1a, operator.lt, num(a_lo), None),
                                             (s0a, s1a, operator.gt, num(a_hi), None),
                                             (s0b, s1b, operator.lt, f"g{j}_lo", lo_cap),
                                             (s0b, s1b, operator.gt, f"g{j}_hi", hi_floor)):
            ends = list(dict.fromkeys((e0, e1)))
            fixed = [e for e in ends if _is_number(e) and _is_number(bound)]
            if any(not beyond(float(e), float(bound)) for e in fixed):
                continue
            if known is not None and any(_is_number(e) and not beyond(float(e), known) for e in ends):
                continue  # that end is never beyond this bound
            terms = [f"{e} {'<' if beyond is operator.lt else '>'} {bound}" for e in ends if e not in fixed]
            reject.append(f"({' and '.join(terms)})" if terms else "True")
        src.append(f"        if not ({' or '.join(reject) or 'False'}):")
        if seg[:2] == seg[2:]:  # a point: its distance from each part's segment
            for i, g in members:
                src += [f"            if not apart({tool_segment(i)}, ({s0a}, {s0b}, {s1a}, {s1b}), {num(g)}):",
                        "                return False"]
            continue
        # a segment along the link: a part with both ends at least g to one side of the link's line is apart from
        # it; the segments' distance otherwise
        inv = num(1.0 / (2.0 * p.half[0]))
        src.append(f"            ua, ub = ({s1a} - {s0a}) * {inv}, ({s1b} - {s0b}) * {inv}")
        for i, g in members:
            e0a, e0b, e1a, e1b = tool_ends(i)
            gg = num(g)
            src += [f"            d0 = ({e0a} - {s0a}) * ub - ({e0b} - {s0b}) * ua",
                    f"            d1 = ({e1a} - {s0a}) * ub - ({e1b} - {s0b}) * ua",
                    f"            if (d0 < {gg} or d1 < {gg}) and (d0 > -{gg} or d1 > -{gg}) and not apart("
                    f"({e0a}, {e0b}, {e1a}, {e1b}), ({s0a}, {s0b}, {s1a}, {s1b}), {gg}):",
                    "                return False"]
    src.append("    return True")
    src = [line.replace("ROLL_NAMES", ", ".join(roll_names)) for line in src]
    src += ["def roll_boxes(sr, cr):", "    asr, acr = abs(sr), abs(cr)", *roll_src,
            f"    return ({', '.join(roll_names)},)"]
    scope = {"cos": math.cos, "sin": math.sin, "apart": _segments_apart, "per_roll": {}}
    exec("\n".join(src), scope)  # noqa: S102 (our own text, from the arm's numbers)
    check = scope["check"]
    check.source = "\n".join(src)
    return check
