#!/usr/bin/python3
"""Generate the CAT 797F-like truck description (model.md section 4, Tables 1-5).

Run from anywhere (paths are relative to this repository):

    python3 scripts/make_truck.py

It (re)writes, deterministically (same bytes on every run):

  meshes/cat797f_chassis.stl    chassis link: frame rails, fuel/hydraulic tanks,
                                engine/radiator block, front bumper, front deck, cab/ROPS
  meshes/cat797f_dump_body.stl  dump_body link: tail, floor, side walls, front wall, canopy
  meshes/cat797f_tyre.stl       tyre_* links: cylinder, axis along the link's y axis
  urdf/cat797f.urdf             20 bodies and the frame link base_link (21 links), 20 tree joints
  config/truck.yaml             what URDF cannot say (berm_sim_truck/1): compliant tyre
                                locks, suspension springs, the loop joint, shafts,
                                drivetrain couplings, load states, terrain contact

and prints a summary: masses, centres of mass, axle loads of the empty and the
loaded truck (g = 9.81), spring and tyre deflections, triangle counts. It exits
non-zero when a check fails: total mass, Table 5 front fractions, closed and
outward-wound meshes, no degenerate triangles, triangle budget, overall
dimensions, clearance of the bodies to the tyres, valid inertias, and the
axle loads recomputed from the written URDF.

Frames (all right-handed, metres): x forward, y left, z up. The chassis link
origin is on the ground plane, straight below the middle of the rear axle, with
the truck at the URDF zero configuration: tyres undeflected and touching the
ground, suspension joints at 0. The dump_body frame coincides with the chassis
frame; all meshes are in the frame of the link that uses them.

Standard library only (runs with /usr/bin/python3, no numpy).
"""
import math
import os
import struct
import sys
import xml.etree.ElementTree as ET

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
G = 9.81  # [m/s^2], as model.md Table 5 uses

# ---------------------------------------------------------------------------
# Published figures (model.md section 4; CAT 797F specification)
# ---------------------------------------------------------------------------
WHEELBASE = 7.195          # Table 1
OVERALL_LENGTH = 15.08     # Table 1, bumper to the body's tail
REAR_WIDTH = 9.529         # Table 1, over the outer rear tyres
TYRE_D = 4.02              # Table 1
TYRE_W = 1.47              # Table 1
ROPS_HEIGHT = 6.526        # height to top of ROPS
LOADED_CLEARANCE = 0.786   # loaded ground clearance, lowest chassis point
# CAT's sheet gives the ROPS height for the EMPTY truck ("Height to Top of
# ROPS (Empty)"); set to "loaded" to place it on the loaded truck instead.
ROPS_STATE = "empty"
REAR_AXLE_TO_TAIL = 3.944  # CAT sheet ("Rear Axle to Tail"); puts the bumper 3.941 m ahead of the front axle
FRONT_TRACK = 6.534        # CAT sheet, centre line front tyre width ("about 6.5 m")
CANOPY_HEIGHT = 7.709      # CAT sheet, front canopy height (top of the canopy)
CANOPY_HALF_WIDTH = 9.755 / 2.0  # CAT sheet, overall canopy width
BODY_HALF_WIDTH = 9.116 / 2.0    # CAT sheet, outside body width
LOADING_HEIGHT = 7.0       # top of the body's side walls (CAT: ~7.0 m empty)
RIM_RADIUS = 0.8           # 63 in rim: inner radius of the tyre, radius of the hub
TYRE_GAP = 0.10            # gap between the inner and outer rear tyres
SUSPENSION_TRAVEL = 0.30   # prismatic limits +-0.3 m
REAR_STRUT_Y = 1.35        # rear struts at y = +-1.35 (between frame rails and inner tyres)

# Table 2 masses [kg]
M_CHASSIS = 180000.0
M_BODY = 52900.0
M_BOGIE = 1000.0
M_KINGPIN = 280.0
M_HUB = 500.0
M_TYRE = 5300.0
M_SHAFT = 1.0              # placeholder: shafts are 1-DoF, only their axial inertia counts
SHAFT_INERTIA = 10.0       # Table 2, kg m^2 about the joint axis
M_PAYLOAD = 360000.0       # section 4: the loaded body gets 360 t extra ...
PAYLOAD_COM_SHIFT_X = -0.8  # ... and its centre of mass moves 0.8 m rearwards
MASS_EMPTY = 269260.0      # Table 2 total 269.3 t (shafts excluded)
MASS_LOADED = 629260.0

# Table 5 static axle loads [kN]; the model reproduces the front fractions
# (the table's totals, 2649 and 6179 kN, are 270.0 t and 629.9 t at g = 9.81,
# not exactly the Table 2 masses).
T5_EMPTY = (1188.0, 1461.0)
T5_LOADED = (2123.0, 4056.0)
FRONT_FRACTION_EMPTY = T5_EMPTY[0] / sum(T5_EMPTY)     # 0.44847
FRONT_FRACTION_LOADED = T5_LOADED[0] / sum(T5_LOADED)  # 0.34358

# Table 4
K_FRONT, C_FRONT = 26e6, 0.2e6      # per front strut
K_REAR, C_REAR = 52e6, 0.4e6        # per rear strut
TYRE_STIFFNESS = [27e6, 135e6, 27e6, 135e6, 108e6, 135e6]  # x y z rx ry rz (hub frame)
TYRE_DAMPING = [0.6e6, 2e6, 0.6e6, 2e6, 2e6, 2e6]
TERRAIN_ELASTICITY = 1.0e10  # tyre-terrain, a linear compliance [N/m] (section 2)
# Tyre rolling resistance f_r: a moment f_r r F_z against each tyre's spin at its
# terrain contact. A calibration to the study's model, not a published figure: the
# study's coast-down decelerates at about 0.5 % of the weight (model.md section 3);
# Table 4's radial damping alone gives 0.245 %, this value the rest
# (docs/fidelity.md, `berm_sim validate coast-down`).
TYRE_ROLLING_RESISTANCE = 0.0027

# Drivetrain ratios (model.md Table 3 names the constraints, not the ratios):
# CAT 797F final drive: differential 1.8:1 times planetary final drive 10.83:1,
# about 19.5:1 in all; a middle gear of the 7-speed transmission ~2:1.
FINAL_DRIVE_RATIO = 19.5   # k: rear shaft speed = k * mean rear wheel speed
GEAR_RATIO = 2.0           # G: main shaft speed = G * rear shaft speed (engaged only)

# Assumed centre-of-mass heights above ground at the URDF zero configuration
# (not published). The body sits on top of the rear tyres (floor 4.40-4.70 m,
# side walls to 7.0 m, canopy at 7.4-7.7 m), so its steel and the payload lie
# above 4.4 m; the chassis carries the rear axle and final drives (2.0 m),
# frame, engine and deck.
CHASSIS_COM_Z = 2.0
BODY_COM_Z = 5.4           # empty body
PAYLOAD_COM_Z = 5.9        # heaped load: floor top 4.7 m + ~1.2 m

# Equivalent solid boxes for the inertias (length x, width y, height z) [m]
CHASSIS_BOX = (12.0, 3.6, 3.0)
BODY_BOX = (13.0, 9.1, 3.3)
PAYLOAD_BOX = (7.2, 8.2, 2.4)   # equivalent box of the heaped payload
KINGPIN_BOX = (0.4, 0.4, 1.0)
BOGIE_BOX = (0.8, 3.2, 0.5)
HUB_WIDTH = 1.2
SHAFT_RADIUS, SHAFT_LENGTH = 0.15, 0.6

MESH_EDGE = 1.0            # faces of the box parts are split into cells <= 1 m
TYRE_SEGMENTS = 48
TRI_MIN, TRI_MAX = 200, 2000
CLEARANCE_MIN = 0.02       # bodies vs tyres, over the whole suspension travel

R = TYRE_D / 2.0
L = WHEELBASE
X_TAIL = -REAR_AXLE_TO_TAIL
X_FRONT = OVERALL_LENGTH - REAR_AXLE_TO_TAIL
Y_OUTER = REAR_WIDTH / 2.0 - TYRE_W / 2.0
Y_INNER = Y_OUTER - TYRE_W - TYRE_GAP
Y_FRONT = FRONT_TRACK / 2.0

ERRORS = []


def check(cond, msg):
    if not cond:
        ERRORS.append(msg)
    return cond


# ---------------------------------------------------------------------------
# Vector helpers
# ---------------------------------------------------------------------------
def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def norm(a):
    return math.sqrt(dot(a, a))


# ---------------------------------------------------------------------------
# Wheel positions (chassis frame, URDF zero configuration)
# ---------------------------------------------------------------------------
FRONT_WHEELS = [("front_left", Y_FRONT), ("front_right", -Y_FRONT)]
REAR_WHEELS = [("rear_left_outer", Y_OUTER), ("rear_left_inner", Y_INNER),
               ("rear_right_inner", -Y_INNER), ("rear_right_outer", -Y_OUTER)]
TYRES = [(n, L, y) for n, y in FRONT_WHEELS] + [(n, 0.0, y) for n, y in REAR_WHEELS]

# ---------------------------------------------------------------------------
# Mass placement: solve for the chassis and empty-body COM x (Table 5)
# ---------------------------------------------------------------------------
M_FRONT_UNSPRUNG = 2 * (M_KINGPIN + M_HUB + M_TYRE)          # at x = L
M_REAR_UNSPRUNG = M_BOGIE + 4 * (M_HUB + M_TYRE)             # at x = 0
M_BODY_LOADED = M_BODY + M_PAYLOAD


def solve_com_x():
    """Moments about the rear axle: front load * L = sum m_i x_i.

    empty:  mc xc + mb xb               = fe Me L - mfu L
    loaded: mc xc + (mb + mp)(xb + dx)  = fl Ml L - mfu L
    """
    me = M_CHASSIS + M_BODY + M_FRONT_UNSPRUNG + M_REAR_UNSPRUNG
    ml = me + M_PAYLOAD
    a = FRONT_FRACTION_EMPTY * me * L - M_FRONT_UNSPRUNG * L
    b = FRONT_FRACTION_LOADED * ml * L - M_FRONT_UNSPRUNG * L - M_BODY_LOADED * PAYLOAD_COM_SHIFT_X
    # [mc mb; mc mb+mp] [xc; xb] = [a; b]
    det = M_CHASSIS * M_BODY_LOADED - M_BODY * M_CHASSIS
    xc = (a * M_BODY_LOADED - M_BODY * b) / det
    xb = (M_CHASSIS * b - M_CHASSIS * a) / det
    return xc, xb


XC, XB = solve_com_x()
# Combined COM of body + payload: (XB + dx, 0, ZBL); the payload's own COM:
ZBL = (M_BODY * BODY_COM_Z + M_PAYLOAD * PAYLOAD_COM_Z) / M_BODY_LOADED
COM_SHIFT = (PAYLOAD_COM_SHIFT_X, 0.0, ZBL - BODY_COM_Z)
PAYLOAD_COM = tuple(c + s * M_BODY_LOADED / M_PAYLOAD
                    for c, s in zip((XB, 0.0, BODY_COM_Z), COM_SHIFT))


def axle_loads(masses):
    """masses: list of (m, x). Returns (front, rear) in N."""
    mtot = sum(m for m, _ in masses)
    front = G * sum(m * x for m, x in masses) / L
    return front, G * mtot - front


def point_masses(loaded):
    pm = [(M_CHASSIS, XC), (M_FRONT_UNSPRUNG, L), (M_REAR_UNSPRUNG, 0.0)]
    if loaded:
        pm.append((M_BODY_LOADED, XB + PAYLOAD_COM_SHIFT_X))
    else:
        pm.append((M_BODY, XB))
    return pm


def static_state(front, rear, preload_front=None, preload_rear=None):
    """Static loads and deflections for axle loads front/rear [N].

    Tyre (hub-tyre lock) load = wheel load - tyre weight; strut load = wheel
    (axle) load - unsprung weight below the strut. Deflection = load/stiffness.
    Joint position of a strut at rest: q = (load - preload)/k (q > 0: the
    wheel moves up relative to the chassis, the spring is compressed more).
    """
    s = {}
    s["wheel_front"] = front / 2.0
    s["wheel_rear"] = rear / 4.0
    s["tyre_front"] = s["wheel_front"] - M_TYRE * G
    s["tyre_rear"] = s["wheel_rear"] - M_TYRE * G
    s["strut_front"] = front / 2.0 - (M_KINGPIN + M_HUB + M_TYRE) * G
    s["strut_rear"] = (rear - M_REAR_UNSPRUNG * G) / 2.0
    s["dtyre_front"] = s["tyre_front"] / TYRE_STIFFNESS[2] + s["wheel_front"] / TERRAIN_ELASTICITY
    s["dtyre_rear"] = s["tyre_rear"] / TYRE_STIFFNESS[2] + s["wheel_rear"] / TERRAIN_ELASTICITY
    pf = s["strut_front"] if preload_front is None else preload_front
    pr = s["strut_rear"] if preload_rear is None else preload_rear
    s["q_front"] = (s["strut_front"] - pf) / K_FRONT
    s["q_rear"] = (s["strut_rear"] - pr) / K_REAR
    # chassis sinkage relative to the URDF zero configuration at the axles
    s["sink_front"] = s["dtyre_front"] + s["q_front"]
    s["sink_rear"] = s["dtyre_rear"] + s["q_rear"]
    return s


LOADS_EMPTY = axle_loads(point_masses(False))
LOADS_LOADED = axle_loads(point_masses(True))
STATIC_EMPTY = static_state(*LOADS_EMPTY)
PRELOAD_FRONT = STATIC_EMPTY["strut_front"]   # preloads from the EMPTY state
PRELOAD_REAR = STATIC_EMPTY["strut_rear"]
STATIC_LOADED = static_state(*LOADS_LOADED, PRELOAD_FRONT, PRELOAD_REAR)


def sinkage(state, x):
    """Chassis sinkage [m] at longitudinal position x (rigid, small pitch)."""
    return state["sink_rear"] + (state["sink_front"] - state["sink_rear"]) * x / L


# ---------------------------------------------------------------------------
# Mesh primitives. Each part is a closed convex solid; a mesh is a list of
# parts; a triangle is a tuple of three (x, y, z) tuples, counter-clockwise
# seen from outside.
# ---------------------------------------------------------------------------
class Prism:
    """Convex quadrilateral profile in the x-z plane extruded over y0..y1."""

    def __init__(self, name, profile, y0, y1):
        self.name, self.profile, self.y0, self.y1 = name, list(profile), y0, y1
        check(len(profile) == 4, name + ": profile needs 4 corners")
        for i in range(4):  # convex and not degenerate
            a, b, c = profile[i], profile[(i + 1) % 4], profile[(i + 2) % 4]
            cr = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
            check(cr > 1e-9, name + ": profile not convex and counter-clockwise in x-z")

    def triangles(self, h):
        p = self.profile

        def elen(i, j):
            return math.hypot(p[j][0] - p[i][0], p[j][1] - p[i][1])

        nu = max(1, math.ceil(max(elen(0, 1), elen(3, 2)) / h - 1e-9))
        nw = max(1, math.ceil(max(elen(1, 2), elen(0, 3)) / h - 1e-9))
        ny = max(1, math.ceil((self.y1 - self.y0) / h - 1e-9))
        cache = {}

        def vert(i, j, k):
            key = (i, j, k)
            if key not in cache:
                u, w = i / nu, k / nw
                x = ((1 - u) * (1 - w) * p[0][0] + u * (1 - w) * p[1][0]
                     + u * w * p[2][0] + (1 - u) * w * p[3][0])
                z = ((1 - u) * (1 - w) * p[0][1] + u * (1 - w) * p[1][1]
                     + u * w * p[2][1] + (1 - u) * w * p[3][1])
                y = self.y0 + (self.y1 - self.y0) * j / ny
                cache[key] = (x, y, z)
            return cache[key]

        quads = []
        for j in (0, ny):                       # the two caps (y = y0, y1)
            for i in range(nu):
                for k in range(nw):
                    quads.append([vert(i, j, k), vert(i + 1, j, k), vert(i + 1, j, k + 1), vert(i, j, k + 1)])
        for i in (0, nu):                       # sides along profile edges 3 and 1
            for j in range(ny):
                for k in range(nw):
                    quads.append([vert(i, j, k), vert(i, j + 1, k), vert(i, j + 1, k + 1), vert(i, j, k + 1)])
        for k in (0, nw):                       # sides along profile edges 0 and 2
            for i in range(nu):
                for j in range(ny):
                    quads.append([vert(i, j, k), vert(i + 1, j, k), vert(i + 1, j + 1, k), vert(i, j + 1, k)])
        cx = sum(q[0] for q in p) / 4.0
        cz = sum(q[1] for q in p) / 4.0
        centre = (cx, 0.5 * (self.y0 + self.y1), cz)
        tris = []
        for q in quads:
            tris.append(orient((q[0], q[1], q[2]), centre))
            tris.append(orient((q[0], q[2], q[3]), centre))
        return tris

    def aabb(self):
        xs = [q[0] for q in self.profile]
        zs = [q[1] for q in self.profile]
        return (min(xs), self.y0, min(zs)), (max(xs), self.y1, max(zs))


def box(name, x0, x1, y0, y1, z0, z1):
    return Prism(name, [(x0, z0), (x1, z0), (x1, z1), (x0, z1)], y0, y1)


def mirrored(part, name):
    return Prism(name, part.profile, -part.y1, -part.y0)


def orient(tri, centre):
    """Order a triangle of a convex solid counter-clockwise seen from outside."""
    a, b, c = tri
    n = cross(sub(b, a), sub(c, a))
    g = tuple((a[i] + b[i] + c[i]) / 3.0 for i in range(3))
    return (a, b, c) if dot(n, sub(g, centre)) > 0 else (a, c, b)


def cylinder_y(radius, width, segments, n_axial=3, n_rings=3):
    """Closed cylinder centred at the origin, axis along y."""
    cache = {}

    def ring(i, r, y):
        t = 2.0 * math.pi * (i % segments) / segments
        return (r * math.cos(t), y, r * math.sin(t))

    def tread(i, j):
        key = ("t", i % segments, j)
        if key not in cache:
            cache[key] = ring(i, radius, -width / 2.0 + width * j / n_axial)
        return cache[key]

    def cap(side, kring, i):        # kring = 1..n_rings (n_rings = outer edge)
        j = 0 if side < 0 else n_axial
        if kring == n_rings:
            return tread(i, j)
        key = ("c", side, kring, i % segments)
        if key not in cache:
            cache[key] = ring(i, radius * kring / n_rings, side * width / 2.0)
        return cache[key]

    tris = []
    centre = (0.0, 0.0, 0.0)
    for i in range(segments):
        for j in range(n_axial):
            q = [tread(i, j), tread(i + 1, j), tread(i + 1, j + 1), tread(i, j + 1)]
            tris.append(orient((q[0], q[1], q[2]), centre))
            tris.append(orient((q[0], q[2], q[3]), centre))
        for side in (-1, 1):
            c = (0.0, side * width / 2.0, 0.0)
            tris.append(orient((c, cap(side, 1, i), cap(side, 1, i + 1)), centre))
            for k in range(1, n_rings):
                q = [cap(side, k, i), cap(side, k + 1, i), cap(side, k + 1, i + 1), cap(side, k, i + 1)]
                tris.append(orient((q[0], q[1], q[2]), centre))
                tris.append(orient((q[0], q[2], q[3]), centre))
    return tris


# ---------------------------------------------------------------------------
# The geometry
# ---------------------------------------------------------------------------
def rops_top_z():
    """Cab roof height at the zero configuration so that the ROPS top stands
    ROPS_HEIGHT above ground in the ROPS_STATE static state."""
    state = STATIC_EMPTY if ROPS_STATE == "empty" else STATIC_LOADED
    return ROPS_HEIGHT + min(sinkage(state, x) for x in (CAB_X0, CAB_X1))


def lowest_z():
    """Bottom of the front frame rails at the zero configuration so that the
    lowest chassis point is LOADED_CLEARANCE above ground, loaded and at rest."""
    return LOADED_CLEARANCE + max(sinkage(STATIC_LOADED, x) for x in (RAIL_X0, RAIL_X1))


CAB_X0, CAB_X1 = 8.00, 10.20
RAIL_X0, RAIL_X1 = 3.90, 10.50
DECK_Z0, DECK_Z1 = 4.35, 4.55


def chassis_parts():
    zl = lowest_z()
    zr = rops_top_z()
    rail_rear = box("rail_rear_left", -2.60, 2.60, 0.60, 1.10, 2.65, 3.65)
    rail_trans = Prism("rail_transition_left",
                       [(2.10, 2.70), (4.10, zl + 0.06), (4.10, zl + 1.30), (2.10, 3.60)], 0.60, 1.10)
    rail_front = box("rail_front_left", RAIL_X0, RAIL_X1, 0.60, 1.10, zl, zl + 1.35)
    tank = box("fuel_tank", 3.00, 4.90, 1.25, 2.70, 1.40, 2.90)
    parts = [
        rail_rear, mirrored(rail_rear, "rail_rear_right"),
        rail_trans, mirrored(rail_trans, "rail_transition_right"),
        rail_front, mirrored(rail_front, "rail_front_right"),
        box("rear_cross_member", -2.55, -2.15, -1.15, 1.15, 2.70, 3.55),
        tank, mirrored(tank, "hydraulic_tank"),
        box("engine_radiator", 3.70, 10.40, -1.30, 1.30, zl + 1.00, 4.45),
        box("front_bumper", 10.30, X_FRONT, -2.40, 2.40, 1.20, 3.40),
        box("front_deck", 5.00, 10.95, -4.30, 4.30, DECK_Z0, DECK_Z1),
        box("cab_rops", CAB_X0, CAB_X1, 1.20, 3.90, 4.50, zr),
    ]
    return parts


def body_parts():
    yb = BODY_HALF_WIDTH
    wall_rear = Prism("side_wall_rear_left",
                      [(X_TAIL, 3.85), (-1.60, 4.42), (-1.60, LOADING_HEIGHT - 0.05), (X_TAIL, 6.45)],
                      yb - 0.258, yb)
    wall_main = box("side_wall_left", -1.70, 5.75, yb - 0.258, yb, 4.38, LOADING_HEIGHT)
    return [
        Prism("floor_tail", [(X_TAIL, 3.85), (-1.60, 4.42), (-1.60, 4.68), (X_TAIL, 4.20)], -4.40, 4.40),
        box("floor", -1.80, 5.65, -4.40, 4.40, 4.40, 4.70),
        wall_rear, mirrored(wall_rear, "side_wall_rear_right"),
        wall_main, mirrored(wall_main, "side_wall_right"),
        box("front_wall", 5.50, 5.90, -4.45, 4.45, 4.45, 7.55),
        box("canopy", 5.60, 10.90, -CANOPY_HALF_WIDTH, CANOPY_HALF_WIDTH, 7.40, CANOPY_HEIGHT),
    ]


# ---------------------------------------------------------------------------
# STL writing and checking
# ---------------------------------------------------------------------------
def write_stl(path, tris, label):
    header = ("berm_sim scripts/make_truck.py: %s, metres, link frame" % label).encode("ascii")
    header = header[:80].ljust(80, b" ")
    out = [header, struct.pack("<I", len(tris))]
    for a, b, c in tris:
        n = cross(sub(b, a), sub(c, a))
        ln = norm(n)
        n = (n[0] / ln, n[1] / ln, n[2] / ln) if ln > 0 else (0.0, 0.0, 0.0)
        out.append(struct.pack("<12fH", *n, *a, *b, *c, 0))
    data = b"".join(out)
    with open(path, "wb") as f:
        f.write(data)
    return data


def read_stl(path):
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack_from("<I", data, 80)
    if len(data) != 84 + 50 * n:
        raise ValueError("%s: size %d is not 84 + 50 * %d" % (path, len(data), n))
    tris = []
    for t in range(n):
        v = struct.unpack_from("<12f", data, 84 + 50 * t)
        tris.append((v[3:6], v[6:9], v[9:12]))
    return tris


def mesh_report(path, expected_parts):
    """Closedness, winding, degeneracy and volume of a binary STL, from the
    file's float32 coordinates. Returns (triangles, components, volumes)."""
    tris = read_stl(path)
    name = os.path.relpath(path, ROOT)
    directed = {}
    parent = {}

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a, b, c in tris:
        area = 0.5 * norm(cross(sub(b, a), sub(c, a)))
        check(area > 1e-6, "%s: degenerate triangle %r" % (name, (a, b, c)))
        for v in (a, b, c):
            parent.setdefault(v, v)
        parent[find(b)] = find(a)
        parent[find(c)] = find(a)
        for e in ((a, b), (b, c), (c, a)):
            directed[e] = directed.get(e, 0) + 1
    bad = 0
    for (a, b), cnt in directed.items():
        if cnt != 1 or directed.get((b, a), 0) != 1:
            bad += 1
    check(bad == 0, "%s: %d directed edges not matched by exactly one opposite edge "
          "(not closed or not consistently wound)" % (name, bad))
    vols = {}
    for a, b, c in tris:
        r = find(a)
        vols[r] = vols.get(r, 0.0) + dot(a, cross(b, c)) / 6.0
    check(len(vols) == expected_parts, "%s: %d connected parts, expected %d" % (name, len(vols), expected_parts))
    for v in vols.values():
        check(v > 0, "%s: a part has non-positive signed volume %.6g (inward winding)" % (name, v))
    check(TRI_MIN <= len(tris) <= TRI_MAX, "%s: %d triangles, outside %d..%d" % (name, len(tris), TRI_MIN, TRI_MAX))
    return len(tris), len(vols), sorted(vols.values(), reverse=True)


# ---------------------------------------------------------------------------
# Clearance: chassis/body parts vs tyres over the suspension travel (2-D, in x-z)
# ---------------------------------------------------------------------------
def _seg_dist(p, a, b):
    abx, abz = b[0] - a[0], b[1] - a[1]
    t = ((p[0] - a[0]) * abx + (p[1] - a[1]) * abz) / (abx * abx + abz * abz)
    t = max(0.0, min(1.0, t))
    return math.hypot(p[0] - a[0] - t * abx, p[1] - a[1] - t * abz)


def _inside(p, poly):
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        if (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) < 0:
            return False
    return True


def _segs_cross(a, b, c, d):
    def o(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    return o(a, b, c) * o(a, b, d) < 0 and o(c, d, a) * o(c, d, b) < 0


def seg_poly_dist(a, b, poly):
    if _inside(a, poly) or _inside(b, poly):
        return 0.0
    best = float("inf")
    for i in range(len(poly)):
        c, d = poly[i], poly[(i + 1) % len(poly)]
        if _segs_cross(a, b, c, d):
            return 0.0
        best = min(best, _seg_dist(a, c, d), _seg_dist(b, c, d), _seg_dist(c, a, b), _seg_dist(d, a, b))
    return best


def clearances(parts, label):
    worst = (float("inf"), "")
    for part in parts:
        for tname, tx, ty in TYRES:
            if part.y1 <= ty - TYRE_W / 2.0 - CLEARANCE_MIN or part.y0 >= ty + TYRE_W / 2.0 + CLEARANCE_MIN:
                continue
            d = seg_poly_dist((tx, R - SUSPENSION_TRAVEL), (tx, R + SUSPENSION_TRAVEL), part.profile) - R
            if d < worst[0]:
                worst = (d, "%s/%s vs tyre_%s" % (label, part.name, tname))
    check(worst[0] >= CLEARANCE_MIN, "clearance %.3f m < %.3f m: %s" % (worst[0], CLEARANCE_MIN, worst[1]))
    return worst


# ---------------------------------------------------------------------------
# Inertia
# ---------------------------------------------------------------------------
def box_inertia(m, dims):
    a, b, c = dims
    return (m * (b * b + c * c) / 12.0, m * (a * a + c * c) / 12.0, m * (a * a + b * b) / 12.0)


def tube_inertia_y(m, ro, ri, w):
    """Thick-walled cylinder, axis y: (ixx, iyy, izz)."""
    s = ro * ro + ri * ri
    ix = m * (3.0 * s + w * w) / 12.0
    return (ix, m * s / 2.0, ix)


def check_inertia(name, i3):
    ixx, iyy, izz = i3
    ok = min(i3) > 0 and ixx + iyy >= izz and iyy + izz >= ixx and ixx + izz >= iyy
    check(ok, "%s: inertia %r not physical (positive, triangle inequality)" % (name, i3))


def combined_loaded_inertia():
    """Inertia (3x3, link axes) of body + payload about the combined COM."""
    c_new = (XB + COM_SHIFT[0], COM_SHIFT[1], BODY_COM_Z + COM_SHIFT[2])
    out = [[0.0] * 3 for _ in range(3)]
    for m, c, i3 in ((M_BODY, (XB, 0.0, BODY_COM_Z), box_inertia(M_BODY, BODY_BOX)),
                     (M_PAYLOAD, PAYLOAD_COM, box_inertia(M_PAYLOAD, PAYLOAD_BOX))):
        d = sub(c, c_new)
        dd = dot(d, d)
        for r in range(3):
            for s in range(3):
                out[r][s] += (i3[r] if r == s else 0.0) + m * ((dd if r == s else 0.0) - d[r] * d[s])
    return out


# ---------------------------------------------------------------------------
# Number formatting (deterministic)
# ---------------------------------------------------------------------------
def num(v):
    """URDF numbers: up to 9 significant digits, no '-0'."""
    s = "%.9g" % v
    return "0" if s in ("-0", "0") else s


def sci(v):
    """YAML float that both yaml-cpp and YAML 1.1 parsers (PyYAML) read as a
    float: a '.' in the mantissa and a signed exponent, e.g. 2.7e+07."""
    if v == 0:
        return "0.0"
    m, e = ("%.6e" % v).split("e")
    m = m.rstrip("0")
    if m.endswith("."):
        m += "0"
    e = int(e)
    return "%se%s%02d" % (m, "+" if e >= 0 else "-", abs(e))


def dec(v, digits=6):
    s = ("%." + str(digits) + "f") % v
    s = s.rstrip("0")
    if s.endswith("."):
        s += "0"
    return "0.0" if s in ("-0.0",) else s


# ---------------------------------------------------------------------------
# URDF
# ---------------------------------------------------------------------------
HALF_PI = num(math.pi / 2.0)
PKG = "package://berm_sim/meshes/"


def xyz(v):
    return " ".join(num(c) for c in v)


def inertial_xml(m, com, i3, ind="    "):
    return (f'{ind}<inertial>\n'
            f'{ind}  <origin xyz="{xyz(com)}" rpy="0 0 0"/>\n'
            f'{ind}  <mass value="{num(m)}"/>\n'
            f'{ind}  <inertia ixx="{num(i3[0])}" ixy="0" ixz="0" iyy="{num(i3[1])}" iyz="0" izz="{num(i3[2])}"/>\n'
            f'{ind}</inertial>\n')


def geom_xml(kind, geometry, origin=((0, 0, 0), "0 0 0"), material=None, ind="    "):
    mat = f'{ind}  <material name="{material}"/>\n' if material and kind == "visual" else ""
    return (f'{ind}<{kind}>\n'
            f'{ind}  <origin xyz="{xyz(origin[0])}" rpy="{origin[1]}"/>\n'
            f'{ind}  <geometry>\n{ind}    {geometry}\n{ind}  </geometry>\n'
            f'{mat}{ind}</{kind}>\n')


def link_xml(name, comment, m, com, i3, visual, collision, vorigin=None, corigin=None, material=None):
    check_inertia(name, i3)
    vo = vorigin or ((0, 0, 0), "0 0 0")
    co = corigin or vo
    return (f'  <!-- {comment} -->\n  <link name="{name}">\n'
            + inertial_xml(m, com, i3)
            + geom_xml("visual", visual, vo, material)
            + geom_xml("collision", collision, co)
            + '  </link>\n')


def joint_xml(name, jtype, parent, child, origin, axis=None, limit=None, comment=None):
    s = f'  <!-- {comment} -->\n' if comment else ""
    s += (f'  <joint name="{name}" type="{jtype}">\n'
          f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
          f'    <origin xyz="{xyz(origin)}" rpy="0 0 0"/>\n')
    if axis:
        s += f'    <axis xyz="{xyz(axis)}"/>\n'
    if limit:
        s += (f'    <limit lower="{num(limit[0])}" upper="{num(limit[1])}" '
              f'effort="{num(limit[2])}" velocity="{num(limit[3])}"/>\n')
    return s + '  </joint>\n'


SHAFTS = [("engine_shaft", (7.6, 0.0, 2.9), "engine output (C175-20)"),
          ("main_shaft", (4.2, 0.0, 2.4), "torque converter output / transmission input"),
          ("rear_shaft", (1.0, 0.0, R), "transmission output / differential input")]


def make_urdf():
    kp = box_inertia(M_KINGPIN, KINGPIN_BOX)
    hub = tube_inertia_y(M_HUB, RIM_RADIUS, 0.0, HUB_WIDTH)
    tyre = tube_inertia_y(M_TYRE, R, RIM_RADIUS, TYRE_W)
    bogie = box_inertia(M_BOGIE, BOGIE_BOX)
    shaft = (SHAFT_INERTIA, 0.6 * SHAFT_INERTIA, 0.6 * SHAFT_INERTIA)
    cyl_y = ((0, 0, 0), f"{HALF_PI} 0 0")      # URDF cylinders lie along z: turn z onto y
    s = ['<?xml version="1.0"?>\n',
         '<!-- Generated by scripts/make_truck.py: edit the script and rerun it, not this file.\n'
         '     CAT 797F-like haul truck, model.md section 4 (Tables 1-5); extensions in\n'
         '     config/truck.yaml. Frames: x forward, y left, z up; chassis origin on the\n'
         '     ground below the middle of the rear axle at the zero configuration\n'
         '     (tyres undeflected, suspension joints at 0). -->\n',
         '<robot name="cat797f">\n',
         '  <material name="cat_yellow"><color rgba="0.96 0.70 0.05 1"/></material>\n',
         '  <material name="body_grey"><color rgba="0.55 0.55 0.52 1"/></material>\n',
         '  <material name="tyre_black"><color rgba="0.08 0.08 0.08 1"/></material>\n',
         '  <material name="steel"><color rgba="0.35 0.35 0.38 1"/></material>\n\n']
    mesh = lambda f: f'<mesh filename="{PKG}{f}"/>'
    s.append(link_xml("chassis", "Table 2 chassis, 180 t (frame, engine, axles, deck, cab)",
                      M_CHASSIS, (XC, 0.0, CHASSIS_COM_Z), box_inertia(M_CHASSIS, CHASSIS_BOX),
                      mesh("cat797f_chassis.stl"), mesh("cat797f_chassis.stl"), material="cat_yellow"))
    s.append(link_xml("dump_body", "Table 2 dump body, EMPTY 52.9 t; payload: config/truck.yaml load_states",
                      M_BODY, (XB, 0.0, BODY_COM_Z), box_inertia(M_BODY, BODY_BOX),
                      mesh("cat797f_dump_body.stl"), mesh("cat797f_dump_body.stl"), material="body_grey"))
    s.append(joint_xml("dump_body_lock", "fixed", "chassis", "dump_body", (0, 0, 0),
                       comment="Table 3 chassis-body lock 6D"))
    # rear bogie: frame at the left rear strut
    bog_c = (0.0, -REAR_STRUT_Y, 0.0)
    s.append(link_xml("rear_bogie", "Table 2 rear bogie (rear axle housing), 1 t; frame at the left rear strut",
                      M_BOGIE, bog_c, bogie,
                      '<box size="%s"/>' % xyz(BOGIE_BOX), '<box size="%s"/>' % xyz(BOGIE_BOX),
                      vorigin=(bog_c, "0 0 0"), material="steel"))
    s.append(joint_xml("rear_suspension_left", "prismatic", "chassis", "rear_bogie", (0.0, REAR_STRUT_Y, R),
                       (0, 0, 1), (-SUSPENSION_TRAVEL, SUSPENSION_TRAVEL, 1e7, 10.0),
                       comment="Table 3 rear suspension (left strut); the right strut closes a loop: "
                               "config/truck.yaml loop_joints; spring: springs"))
    for side, y in FRONT_WHEELS:
        kn = "kingpin_" + side.split("_")[1]
        s.append(link_xml(kn, "Table 2 steering kingpin, 0.28 t; frame at the wheel centre",
                          M_KINGPIN, (0, 0, 0), kp, '<box size="%s"/>' % xyz(KINGPIN_BOX),
                          '<box size="%s"/>' % xyz(KINGPIN_BOX), material="steel"))
        s.append(joint_xml("front_suspension_" + side.split("_")[1], "prismatic", "chassis", kn, (L, y, R),
                           (0, 0, 1), (-SUSPENSION_TRAVEL, SUSPENSION_TRAVEL, 1e7, 10.0),
                           comment="Table 3 front suspension; spring: config/truck.yaml springs"))
    for side, y in FRONT_WHEELS + REAR_WHEELS:
        hub_name, tyre_name = "hub_" + side, "tyre_" + side
        s.append(link_xml(hub_name, "Table 2 wheel hub, 0.5 t (rim)", M_HUB, (0, 0, 0), hub,
                          f'<cylinder radius="{num(RIM_RADIUS)}" length="{num(HUB_WIDTH)}"/>',
                          f'<cylinder radius="{num(RIM_RADIUS)}" length="{num(HUB_WIDTH)}"/>',
                          vorigin=cyl_y, material="steel"))
        if side.startswith("front"):
            s.append(joint_xml("front_wheel_" + side.split("_")[1], "continuous",
                               "kingpin_" + side.split("_")[1], hub_name, (0, 0, 0), (0, 1, 0),
                               comment="Table 3 wheel axle hinge"))
        else:
            s.append(joint_xml("rear_wheel_" + side[len("rear_"):], "continuous", "rear_bogie", hub_name,
                               (0.0, y - REAR_STRUT_Y, 0.0), (0, 1, 0), comment="Table 3 wheel axle hinge"))
        s.append(link_xml(tyre_name, "Table 2 tyre 59/80R63, 5.3 t: thick-walled cylinder r %s..%s m"
                          % (num(RIM_RADIUS), num(R)), M_TYRE, (0, 0, 0), tyre,
                          mesh("cat797f_tyre.stl"),
                          f'<cylinder radius="{num(R)}" length="{num(TYRE_W)}"/>',
                          corigin=cyl_y, material="tyre_black"))
        s.append(joint_xml("tyre_mount_" + side, "fixed", hub_name, tyre_name, (0, 0, 0),
                           comment="Table 3 tyre-hub lock: compliant 6D, config/truck.yaml compliant_joints"))
    cyl_x = ((0, 0, 0), f"0 {HALF_PI} 0")
    for name, pos, role in SHAFTS:
        s.append(link_xml(name, "Table 2 %s, 1-DoF: %s kg m^2 about x; the 1 kg mass is a placeholder "
                          "(ignored: a 1-DoF shaft)" % (role, num(SHAFT_INERTIA)), M_SHAFT, (0, 0, 0), shaft,
                          f'<cylinder radius="{num(SHAFT_RADIUS)}" length="{num(SHAFT_LENGTH)}"/>',
                          f'<cylinder radius="{num(SHAFT_RADIUS)}" length="{num(SHAFT_LENGTH)}"/>',
                          vorigin=cyl_x, material="steel"))
        s.append(joint_xml(name + "_joint", "continuous", "chassis", name, pos, (1, 0, 0),
                           comment="shaft rotation about x; coupled by config/truck.yaml couplings"))
    # REP 105's base frame: a massless frame link (no body in the simulation),
    # last in the document so every body keeps its place in the link order.
    s.append('  <!-- REP 105 base frame: a massless frame link at the chassis origin (no body of its own) -->\n'
             '  <link name="base_link"/>\n')
    s.append(joint_xml("base_link_joint", "fixed", "chassis", "base_link", (0, 0, 0),
                       comment="base_link = the chassis frame (the ROS node's base_frame)"))
    s.append('</robot>\n')
    return "".join(s)


# ---------------------------------------------------------------------------
# Re-read the written URDF and recompute the axle loads from it
# ---------------------------------------------------------------------------
def rpy_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr]]


def urdf_check(path):
    root = ET.parse(path).getroot()
    links = {l.get("name"): l for l in root.findall("link")}
    joints = root.findall("joint")
    parent_of = {}
    for j in joints:
        parent_of[j.find("child").get("link")] = j
    check(len(links) == 21, "URDF: %d links, expected 21" % len(links))
    check(len(joints) == 20, "URDF: %d joints, expected 20" % len(joints))
    check(links["base_link"].find("inertial") is None, "URDF: base_link must be a massless frame link")
    roots = [n for n in links if n not in parent_of]
    check(roots == ["chassis"], "URDF: root links %r, expected ['chassis']" % roots)

    def pose(name):  # rotation, translation of the link frame in the chassis frame
        if name not in parent_of:
            return [[1, 0, 0], [0, 1, 0], [0, 0, 1]], (0.0, 0.0, 0.0)
        j = parent_of[name]
        rp, tp = pose(j.find("parent").get("link"))
        o = j.find("origin")
        t = tuple(float(v) for v in o.get("xyz").split())
        rj = rpy_matrix(*[float(v) for v in o.get("rpy").split()])
        rot = [[sum(rp[a][k] * rj[k][b] for k in range(3)) for b in range(3)] for a in range(3)]
        tr = tuple(tp[a] + sum(rp[a][k] * t[k] for k in range(3)) for a in range(3))
        return rot, tr

    pm, mtot = {}, 0.0
    for name, l in links.items():
        if name.endswith("_shaft") or name == "base_link":
            continue  # 1-DoF shafts: mass ignored; base_link: a frame, no mass
        m = float(l.find("inertial/mass").get("value"))
        c = tuple(float(v) for v in l.find("inertial/origin").get("xyz").split())
        rot, t = pose(name)
        cw = tuple(t[a] + sum(rot[a][k] * c[k] for k in range(3)) for a in range(3))
        pm[name] = (m, cw[0])
        mtot += m
        if name in ("chassis", "dump_body"):
            check(abs(cw[1]) < 1e-9, "URDF: %s COM off the centre line" % name)
    check(abs(mtot - MASS_EMPTY) < 1e-6, "URDF: total mass %.3f kg (shafts excluded), expected %.1f" % (mtot, MASS_EMPTY))
    f, r = axle_loads(list(pm.values()))
    check(abs(f / (f + r) - FRONT_FRACTION_EMPTY) < 1e-9, "URDF: empty front fraction %.6f" % (f / (f + r)))
    # loaded: the body link gets the payload (yaml load_states.loaded)
    mb, xb = pm["dump_body"]
    pm["dump_body"] = (mb + M_PAYLOAD, xb + COM_SHIFT[0])
    fl, rl = axle_loads(list(pm.values()))
    check(abs(fl / (fl + rl) - FRONT_FRACTION_LOADED) < 1e-9, "URDF: loaded front fraction %.6f" % (fl / (fl + rl)))
    # tyre positions
    for tname, tx, ty in TYRES:
        _, t = pose("tyre_" + tname)
        check(abs(t[0] - tx) < 1e-9 and abs(t[1] - ty) < 1e-9 and abs(t[2] - R) < 1e-9,
              "URDF: tyre_%s at %r" % (tname, t))
    return (f, r), (fl, rl)


# ---------------------------------------------------------------------------
# YAML
# ---------------------------------------------------------------------------
def vec(vs, f=sci):
    return "[" + ", ".join(f(v) for v in vs) + "]"


def make_yaml():
    se, sl = STATIC_EMPTY, STATIC_LOADED
    ic = combined_loaded_inertia()
    ip = box_inertia(M_PAYLOAD, PAYLOAD_BOX)
    y = []
    a = y.append
    a("# Generated by scripts/make_truck.py: edit the script and rerun it, not this file.")
    a("# Truck extensions that URDF cannot express, keyed by the names in urdf/cat797f.urdf")
    a("# (model.md section 4). SI units. Frames: those of the URDF (x forward, y left, z up;")
    a("# chassis origin on the ground below the middle of the rear axle, at the zero")
    a("# configuration: tyres undeflected and touching the ground, suspension joints at 0).")
    a("# Floats are written with a '.' and a signed exponent (2.7e+07) so that YAML 1.1")
    a("# parsers read them as floats too.")
    a("format: berm_sim_truck/1")
    a("urdf: package://berm_sim/urdf/cat797f.urdf")
    a("")
    a("# Compliant 6D locks (the two-body tyre, model.md Table 4). Each replaces the URDF fixed")
    a("# joint of that name (parent hub, child tyre, joint frame = hub frame = tyre frame at")
    a("# rest: origin at the wheel centre, y along the axle). stiffness/damping per direction")
    a("# of the joint frame: [x, y, z, rot_x, rot_y, rot_z]; N/m, N m/rad; N s/m, N m s/rad.")
    a("# x, z: radial (27e6); y: lateral (135e6); rot_x, rot_z: bending (135e6); rot_y:")
    a("# torsion about the axle (108e6). Zero force when the tyre frame coincides with the hub's.")
    a("compliant_joints:")
    for side, _ in FRONT_WHEELS + REAR_WHEELS:
        a("  tyre_mount_%s: {stiffness: %s, damping: %s}" % (side, vec(TYRE_STIFFNESS), vec(TYRE_DAMPING)))
    a("")
    a("# Lock-1D spring-dampers along prismatic joints' axes (Table 4), one per strut.")
    a("# q: the joint position (child along +axis relative to the parent: q > 0 moves the")
    a("# wheel up towards the chassis, compressing the strut). Force on the child along +axis:")
    a("#   f = -(preload + stiffness * q + damping * dq/dt),   the parent gets -f.")
    a("# preload [N] is the strut force at q = 0, computed from the EMPTY truck's static loads,")
    a("# so the empty truck rests at q = 0; equivalently, a 1D lock whose zero-force position is")
    a("# q_free = -preload/stiffness. The springs are physical, so the loaded truck sinks:")
    a("#   empty:  front q = 0, rear q = 0")
    a("#   loaded: front q = %s m, rear q = %s m (the extra load / stiffness)" % (dec(sl["q_front"], 4), dec(sl["q_rear"], 4)))
    a("# Static strut loads (load/stiffness = deflection from the unloaded length):")
    a("#   empty:  front %s N (%s m), rear %s N (%s m)" % (sci(se["strut_front"]), dec(se["strut_front"] / K_FRONT, 4),
                                                         sci(se["strut_rear"]), dec(se["strut_rear"] / K_REAR, 4)))
    a("#   loaded: front %s N (%s m), rear %s N (%s m)" % (sci(sl["strut_front"]), dec(sl["strut_front"] / K_FRONT, 4),
                                                         sci(sl["strut_rear"]), dec(sl["strut_rear"] / K_REAR, 4)))
    a("springs:")
    for j in ("front_suspension_left", "front_suspension_right"):
        a("  %s: {stiffness: %s, damping: %s, preload: %s}" % (j, sci(K_FRONT), sci(C_FRONT), sci(PRELOAD_FRONT)))
    for j in ("rear_suspension_left", "rear_suspension_right"):
        a("  %s: {stiffness: %s, damping: %s, preload: %s}" % (j, sci(K_REAR), sci(C_REAR), sci(PRELOAD_REAR)))
    a("")
    a("# Joints a URDF tree cannot hold (closing loops). origin: the joint frame in the parent")
    a("# link's frame. At q = 0 the joint frame is fixed to the child where the URDF tree's zero")
    a("# configuration puts it: here (0, %s, 0) in the rear_bogie frame (the bogie frame is at" % dec(-2 * REAR_STRUT_Y, 3))
    a("# the left strut, y = +%s). The two rear struts are parallel prismatic joints on one" % dec(REAR_STRUT_Y, 3))
    a("# body: their rotational locks are redundant (the direct solver must tolerate that).")
    a("loop_joints:")
    a("  rear_suspension_right: {type: prismatic, parent: chassis, child: rear_bogie, "
      "origin: {xyz: %s, rpy: [0.0, 0.0, 0.0]}, axis: [0.0, 0.0, 1.0], limit: {lower: %s, upper: %s}}"
      % (vec((0.0, -REAR_STRUT_Y, R), lambda v: dec(v, 4)), dec(-SUSPENSION_TRAVEL, 3), dec(SUSPENSION_TRAVEL, 3)))
    a("")
    a("# 1-DoF shaft links (inertia about the joint axis, kg m^2). Their URDF mass (1 kg) and")
    a("# inertia about the other axes are placeholders: a shaft only rotates about its joint axis.")
    a("shafts: {engine_shaft: %s, main_shaft: %s, rear_shaft: %s}" % ((dec(SHAFT_INERTIA, 1),) * 3))
    a("")
    a("# 1D Pfaffian velocity constraints sum_i ratio_i * omega_i = 0 on joint velocities")
    a("# (model.md Table 3); omega_i: the URDF joint velocity of joint i (child relative to")
    a("# parent about the joint axis; wheels: +y = rolling forward). Ratios: a middle gear of")
    a("# the 7-speed transmission G = %s (main shaft = G * rear shaft), used only when engaged;" % dec(GEAR_RATIO, 2))
    a("# differential x planetary final drive k = %s (CAT 797F: 1.8 x 10.83), rear shaft =" % dec(FINAL_DRIVE_RATIO, 2))
    a("# k * mean of the four rear wheels, so each rear wheel term is -k/4.")
    a("couplings:")
    a("  torque_converter: {terms: [{joint: engine_shaft_joint, ratio: 1.0}, {joint: main_shaft_joint, ratio: -1.0}]}")
    a("  gear_box: {terms: [{joint: main_shaft_joint, ratio: 1.0}, {joint: rear_shaft_joint, ratio: %s}], "
      "engaged: false}   # false = neutral" % dec(-GEAR_RATIO, 4))
    terms = ", ".join("{joint: rear_wheel_%s, ratio: %s}" % (s[len("rear_"):], dec(-FINAL_DRIVE_RATIO / 4.0, 6))
                      for s, _ in REAR_WHEELS)
    a("  differential: {terms: [{joint: rear_shaft_joint, ratio: 1.0}, %s]}" % terms)
    a("")
    a("# Load states. empty: the URDF as it is. loaded: the payload (model.md section 4) is added")
    a("# to `link` as a second rigid mass:")
    a("#   mass   m' = m + extra_mass")
    a("#   COM    c' = c + com_shift                      (link frame; c = the URDF inertial origin)")
    a("#   the payload's own COM  p = c + com_shift * m'/extra_mass")
    a("#   inertia about c' = I + m S(c - c') + diag(extra_inertia) + extra_mass S(p - c'),")
    a("#   S(d) = |d|^2 1 - d d^T (parallel axes); extra_inertia: the payload's own principal")
    a("#   inertia about p, link axes (an equivalent solid box %s x %s x %s m)." % PAYLOAD_BOX)
    a("# Here: c' = (%s, 0, %s), p = (%s, 0, %s);" % (dec(XB + COM_SHIFT[0], 4), dec(BODY_COM_Z + COM_SHIFT[2], 4),
                                                     dec(PAYLOAD_COM[0], 4), dec(PAYLOAD_COM[2], 4)))
    a("# combined inertia about c': ixx %s, iyy %s, izz %s, ixz %s kg m^2." % (sci(ic[0][0]), sci(ic[1][1]),
                                                                               sci(ic[2][2]), sci(ic[0][2])))
    a("# Static axle loads (g = 9.81): empty %s / %s kN, loaded %s / %s kN front/rear." %
      (dec(LOADS_EMPTY[0] / 1e3, 1), dec(LOADS_EMPTY[1] / 1e3, 1), dec(LOADS_LOADED[0] / 1e3, 1), dec(LOADS_LOADED[1] / 1e3, 1)))
    a("load_states:")
    a("  empty: {}")
    a("  loaded: {link: dump_body, extra_mass: %s, com_shift: %s, extra_inertia: %s}"
      % (dec(M_PAYLOAD, 1), vec(COM_SHIFT, lambda v: dec(v, 6)), vec(ip)))
    a("")
    a("# Tyre-terrain contact (model.md section 2): elasticity a linear compliance [N/m].")
    a("# rolling_resistance: f_r of a moment f_r r F_z against the tyre's spin, calibrated")
    a("# so that the coast-down gives the study's model figure of about 0.5 % of the weight")
    a("# (Table 4's damping alone: 0.245 %); not a published figure (docs/fidelity.md).")
    a("terrain_contact: {elasticity: %s, restitution: 0.0, friction: 0.8, rolling_resistance: %s}"
      % (sci(TERRAIN_ELASTICITY), TYRE_ROLLING_RESISTANCE))
    a("# Scenarios run in neutral without braking or driving (no driver action) [N m].")
    a("drivetrain: {brake_torque: 0.0, drive_torque: 0.0}")
    return "\n".join(y) + "\n"


# ---------------------------------------------------------------------------
def main():
    for d in ("meshes", "urdf", "config"):
        os.makedirs(os.path.join(ROOT, d), exist_ok=True)

    # masses
    me = M_CHASSIS + M_BODY + M_FRONT_UNSPRUNG + M_REAR_UNSPRUNG
    check(abs(me - MASS_EMPTY) < 1e-6, "total mass %.1f kg, expected %.1f" % (me, MASS_EMPTY))
    check(abs(me + M_PAYLOAD - MASS_LOADED) < 1e-6, "loaded mass %.1f kg" % (me + M_PAYLOAD))
    fe = LOADS_EMPTY[0] / sum(LOADS_EMPTY)
    fl = LOADS_LOADED[0] / sum(LOADS_LOADED)
    check(abs(fe - FRONT_FRACTION_EMPTY) < 1e-12, "empty front fraction %.6f" % fe)
    check(abs(fl - FRONT_FRACTION_LOADED) < 1e-12, "loaded front fraction %.6f" % fl)
    check(abs(STATIC_EMPTY["q_front"]) < 1e-12 and abs(STATIC_EMPTY["q_rear"]) < 1e-12, "empty q not 0")
    for q in (STATIC_LOADED["q_front"], STATIC_LOADED["q_rear"], -PRELOAD_FRONT / K_FRONT, -PRELOAD_REAR / K_REAR):
        check(abs(q) < SUSPENSION_TRAVEL, "static suspension position %.3f m outside the limits" % q)
    check(XB + PAYLOAD_COM_SHIFT_X > X_TAIL and XC < X_FRONT, "COM outside the truck")

    # meshes
    chassis, body = chassis_parts(), body_parts()
    meshes = [("cat797f_chassis.stl", "chassis", chassis, None),
              ("cat797f_dump_body.stl", "dump_body", body, None),
              ("cat797f_tyre.stl", "tyre_*", None, cylinder_y(R, TYRE_W, TYRE_SEGMENTS))]
    counts = {}
    for fname, link, parts, tris in meshes:
        if tris is None:
            tris = [t for p in parts for t in p.triangles(MESH_EDGE)]
        path = os.path.join(ROOT, "meshes", fname)
        write_stl(path, tris, "%s (%s)" % (fname[:-4], link))
        counts[fname] = mesh_report(path, len(parts) if parts else 1) + (link,)

    # dimensions from the meshes and tyre placement
    lo = lambda parts, i: min(p.aabb()[0][i] for p in parts)
    hi = lambda parts, i: max(p.aabb()[1][i] for p in parts)
    length = max(hi(chassis, 0), hi(body, 0)) - min(lo(chassis, 0), lo(body, 0), -R)
    check(abs(length - OVERALL_LENGTH) < 1e-9, "overall length %.4f m" % length)
    check(hi(chassis, 0) > hi(body, 0), "the bumper must be the front-most point")
    check(abs(lo(body, 0) - X_TAIL) < 1e-9, "body tail at %.4f" % lo(body, 0))
    width = 2 * (Y_OUTER + TYRE_W / 2.0)
    check(abs(width - REAR_WIDTH) < 1e-9, "rear width %.4f" % width)
    check(abs((Y_OUTER - Y_INNER) - TYRE_W - TYRE_GAP) < 1e-9, "dual gap")
    st_rops = STATIC_EMPTY if ROPS_STATE == "empty" else STATIC_LOADED
    cab = [p for p in chassis if p.name == "cab_rops"][0]
    rops = max(p.aabb()[1][2] - sinkage(st_rops, x) for p in [cab] for x in (p.aabb()[0][0], p.aabb()[1][0]))
    top_all = max(p.aabb()[1][2] - sinkage(st_rops, x) for p in chassis for x in (p.aabb()[0][0], p.aabb()[1][0]))
    check(abs(rops - ROPS_HEIGHT) < 1e-9 and abs(top_all - ROPS_HEIGHT) < 1e-9, "ROPS top %.4f m" % rops)
    clear = min(z - sinkage(STATIC_LOADED, x) for p in chassis for (x, z) in p.profile)
    check(abs(clear - LOADED_CLEARANCE) < 1e-9, "loaded ground clearance %.4f m" % clear)
    body_low = min(z - sinkage(STATIC_LOADED, x) for p in body for (x, z) in p.profile)
    cl_ch = clearances(chassis, "chassis")
    cl_bd = clearances(body, "dump_body")
    bogie_top = R + BOGIE_BOX[2] / 2.0 + SUSPENSION_TRAVEL
    rail_bottom = min(p.aabb()[0][2] for p in chassis if p.name.startswith("rail_rear"))
    check(bogie_top + CLEARANCE_MIN <= rail_bottom, "bogie hits the rear rails at full compression")

    # URDF and YAML
    urdf_path = os.path.join(ROOT, "urdf", "cat797f.urdf")
    with open(urdf_path, "w") as f:
        f.write(make_urdf())
    (uf, ur), (ulf, ulr) = urdf_check(urdf_path)
    with open(os.path.join(ROOT, "config", "truck.yaml"), "w") as f:
        f.write(make_yaml())
    ic = combined_loaded_inertia()
    check_inertia("dump_body loaded", (ic[0][0], ic[1][1], ic[2][2]))

    # summary
    kN = lambda v: "%8.1f" % (v / 1e3)
    print("CAT 797F truck: meshes/, urdf/cat797f.urdf, config/truck.yaml (frames: x fwd, y left, z up;"
          " chassis origin on the ground below the rear axle)")
    print("masses: chassis %.1f t, dump body %.1f t (+%.1f t payload), bogie %.1f t, kingpins 2 x %.2f t,"
          " hubs 6 x %.1f t, tyres 6 x %.1f t; total %.2f t empty, %.2f t loaded (shafts: %g kg m^2, mass ignored)"
          % (M_CHASSIS / 1e3, M_BODY / 1e3, M_PAYLOAD / 1e3, M_BOGIE / 1e3, M_KINGPIN / 1e3, M_HUB / 1e3,
             M_TYRE / 1e3, me / 1e3, (me + M_PAYLOAD) / 1e3, SHAFT_INERTIA))
    print("COM (x, z) [m]: chassis (%.4f, %.2f), empty body (%.4f, %.2f), loaded body (%.4f, %.4f),"
          " payload (%.4f, %.2f); front axle x = %.3f, rear axle x = 0"
          % (XC, CHASSIS_COM_Z, XB, BODY_COM_Z, XB + COM_SHIFT[0], BODY_COM_Z + COM_SHIFT[2],
             PAYLOAD_COM[0], PAYLOAD_COM[2], L))
    print("axle loads (g = %.2f)   front kN  rear kN   total kN  front:rear   Table 5" % G)
    for name, (f_, r_), t5 in (("empty ", LOADS_EMPTY, T5_EMPTY), ("loaded", LOADS_LOADED, T5_LOADED)):
        print("  %s              %s %s %s   %.2f:%.2f    %g / %g kN (%.4f)"
              % (name, kN(f_), kN(r_), kN(f_ + r_), 100 * f_ / (f_ + r_), 100 * r_ / (f_ + r_), t5[0], t5[1],
                 t5[0] / sum(t5)))
    print("  recomputed from the URDF: empty %.1f / %.1f kN, loaded %.1f / %.1f kN"
          % (uf / 1e3, ur / 1e3, ulf / 1e3, ulr / 1e3))
    print("springs: front k %s, rear k %s per strut; preload (empty static) front %.1f kN, rear %.1f kN"
          % (sci(K_FRONT), sci(K_REAR), PRELOAD_FRONT / 1e3, PRELOAD_REAR / 1e3))
    for name, s_ in (("empty ", STATIC_EMPTY), ("loaded", STATIC_LOADED)):
        print("  %s: strut load front %7.1f kN -> %.4f m, rear %7.1f kN -> %.4f m (load/stiffness);"
              " joint q front %+.4f m, rear %+.4f m"
              % (name, s_["strut_front"] / 1e3, s_["strut_front"] / K_FRONT, s_["strut_rear"] / 1e3,
                 s_["strut_rear"] / K_REAR, s_["q_front"], s_["q_rear"]))
        print("          tyre deflection front %.4f m, rear %.4f m; chassis sinkage front %.4f m, rear %.4f m"
              % (s_["dtyre_front"], s_["dtyre_rear"], s_["sink_front"], s_["sink_rear"]))
    print("dimensions: length %.3f m (x %.3f..%.3f), rear width %.3f m (tyre centres y +-%.4f, +-%.4f),"
          " front track %.3f m, wheelbase %.3f m"
          % (length, min(lo(chassis, 0), lo(body, 0)), max(hi(chassis, 0), hi(body, 0)), width, Y_OUTER, Y_INNER,
             FRONT_TRACK, L))
    print("  ROPS top %.3f m (%s, at rest), loaded ground clearance %.3f m, body lowest %.3f m loaded;"
          " tyre clearance chassis %.3f m (%s), body %.3f m (%s), over +-%.1f m travel"
          % (rops, ROPS_STATE, clear, body_low, cl_ch[0], cl_ch[1], cl_bd[0], cl_bd[1], SUSPENSION_TRAVEL))
    print("drivetrain: gear ratio G = %g (neutral: not engaged), final drive k = %g" % (GEAR_RATIO, FINAL_DRIVE_RATIO))
    for fname, (ntri, nparts, vols, link) in counts.items():
        print("mesh %-24s link %-9s %4d triangles, %2d closed parts, volume %.3f m^3 (smallest part %.4f)"
              % (fname, link, ntri, nparts, sum(vols), vols[-1]))
    if ERRORS:
        for e in ERRORS:
            print("ERROR: " + e, file=sys.stderr)
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
