"""Quasi-static half vehicle (one track) of the thesis APC: settlement, suspension, track tension.

Written from the parameter sheet (shared/reference/tracked-vehicle.md) alone: no ``icada`` or
``solver`` import. Planar, x forward, z up, origin at the sprocket axis in the design (CAD)
configuration, in which every spring is at its free length except the tensioner (preloaded) and
every contact just touches. Gravity then settles the vehicle to the equilibrium found here.

Bodies (minimal coordinates): the chassis with sprocket and idler fixed to it (vertical
displacement ``dz`` of the sprocket axis and pitch ``θ``, counter-clockwise in the (x, z) view =
nose up; x is not loaded), five road arms turning by ``α_i`` about pivots on the chassis, each
carrying its road wheel. A vertical linear spring joins each arm (at ``SPRING_LEVER`` behind the
pivot) to the chassis. Under each wheel the track is two springs in series: one wheel–link contact
and the link–ground contact of the links under the wheel; the wheel load ``W_i`` is their common
force (plus the links' own weight in the ground spring). The links of the bottom span rest on the
ground; the other links hang on sprocket and idler (half each).

Track tension: one tension T around the loop (frictionless wheels, no sprocket torque), the loop
is ``N_LINKS × PITCH × (1 + T / EA)`` long, the idler slides along x on the tensioner spring. The
tension's forces on sprocket, wheels and idler, ``T (t_out − t_in)`` with the unit directions of
the spans, enter the statics; settlement and tension are iterated to a fixed point.

Tags as in the sheet: [T] thesis, [F] public file (CH15 = Chrono M113 of 2015), [C] computed,
"chosen" = a choice of this model (docs/vehicle.md gives the reasons).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq, fsolve

__all__ = ["DEFAULTS", "belt_length", "settlement", "static_equilibrium", "track_tension"]

G = 9.81  # m/s², [T]
PITCH = 0.15162  # m, [F] CH15
N_LINKS = 64  # [T]
LINK_MASS = 18.02  # kg, [T]
LINK_EA = 200e9 * 0.01524  # N: E [T] × A = mass / (ρ L) [C]
CHASSIS_MASS = 5489.24 / 2  # kg, half vehicle [T]
CHASSIS_COM = (-2.0105, 0.4879)  # m, [F] CH15
SPROCKET_MASS, IDLER_MASS = 436.67, 429.57  # kg, [T]
WHEEL_MASS, ARM_MASS = 561.07, 75.26  # kg, [T]
WHEEL_X = (-0.6439, -1.3107, -1.9775, -2.6457, -3.3143)  # m, [F]
WHEEL_Z = -0.2172  # m, [F]
PIN_RADIUS_WHEEL = 0.305 + 0.04  # m: rim [F] + pin-line offset (sheet check) [C]
PIN_RADIUS_SPROCKET = PITCH / (2 * np.sin(np.pi / 10))  # m: 10 teeth [F] -> 0.24533 [C]
IDLER_Z, PIN_RADIUS_IDLER = -0.1344, 0.255 + 0.04  # m, [F] + offset
IDLER_X = -3.95813377853  # m, chosen: loop exactly 64 pitches (CH15 -3.9645 [F]); +6.37 mm
ARM_PIVOT = (0.2034, 0.2271)  # m, pivot from the wheel centre, [F] CH15
ARM_COM_FRACTION = 0.5  # chosen: arm centre of mass half-way between pivot and wheel
K_SUSPENSION = 1e6  # N/m, [T]
SPRING_LEVER = 0.17  # m, chosen: spring 0.17 m behind the pivot (lever ratio 0.2034/0.17 = 1.20)
SPRING_LENGTH = 0.25  # m, chosen: design length = free length (no preload, as CH15)
K_CONTACT = 2e6  # N/m per contact, wheel–link and link–ground, [T]
WHEEL_LINK_CONTACTS = 1  # chosen: one wheel–link contact per wheel
GROUND_LINKS_PER_WHEEL = 1  # chosen: pinned links carry no moment: one link under each wheel
GROUND_LINKS = 18  # chosen: bottom span 3.3143 − 0.6439 = 2.6704 m = 17.6 pitches
K_TENSIONER = 1e6  # N/m, [T]
TENSIONER_PRELOAD = 2e4  # N at the design idler position, chosen: Chrono M113 [F]
TENSIONER_LENGTH = 0.75  # m, chosen: design length (Chrono's 0.75 m)

#: All inputs of :func:`static_equilibrium` (override any key).
DEFAULTS = {k: v for k, v in globals().items() if k.isupper() and k != "G"} | {"G": G}


def _rot(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def _cross(r: np.ndarray, f: np.ndarray) -> np.ndarray:
    """z-less planar moment ``r_x f_z − r_z f_x`` (counter-clockwise positive in the x–z view)."""
    return r[..., 0] * f[..., 1] - r[..., 1] * f[..., 0]


# ------------------------------------------------------------------------------------ the belt
def belt_length(circles: np.ndarray) -> tuple[float, np.ndarray]:
    """Length of the belt (m) around circles ``(n, 3)`` rows (x, z, r) in clockwise order, and
    the unit direction ``(n, 2)`` of each span, span k leaving circle k towards circle k+1."""
    c = np.asarray(circles, dtype=float)
    nxt = np.roll(c, -1, axis=0)
    dx, dz = nxt[:, 0] - c[:, 0], nxt[:, 1] - c[:, 1]
    dist = np.hypot(dx, dz)
    phi = np.arctan2(dz, dx)
    psi = phi + np.arccos((c[:, 2] - nxt[:, 2]) / dist)  # touching normal, left of travel
    span = np.sqrt(dist**2 - (c[:, 2] - nxt[:, 2]) ** 2)
    wrap = np.mod(np.roll(psi, 1) - psi, 2 * np.pi)  # clockwise from arriving to leaving normal
    wrap[wrap > 2 * np.pi - 1e-12] = 0.0
    direction = np.column_stack([np.sin(psi), -np.cos(psi)])  # normal turned clockwise by 90°
    return float(span.sum() + (c[:, 2] * wrap).sum()), direction


def _circles(p: dict, wheels: np.ndarray, radii: np.ndarray, idler_x: float) -> np.ndarray:
    rows = [(0.0, 0.0, p["PIN_RADIUS_SPROCKET"])]
    rows += [(w[0], w[1], r) for w, r in zip(wheels, radii, strict=True)]
    rows.append((idler_x, p["IDLER_Z"], p["PIN_RADIUS_IDLER"]))
    return np.array(rows)


def track_tension(params: dict | None = None, wheels=None, radii=None) -> dict:
    """Tension of the loop with the idler on its tensioner (chassis frame).

    Parameters
    ----------
    wheels : (5, 2) float, optional
        Wheel centres in the chassis frame (default: the design positions).
    radii : (5,) float, optional
        Effective pin-line radii at the wheels (default: the design radius).

    Returns
    -------
    dict
        ``tension`` (N), ``idler_shift`` (m, rearward), ``spring_force`` (N), ``pull`` (the idler's
        x-force per unit tension), ``length`` (m, the loop path), ``free_length`` (m, tensioner).
    """
    p = DEFAULTS | (params or {})
    wheels = np.column_stack([p["WHEEL_X"], np.full(5, p["WHEEL_Z"])]) if wheels is None else wheels
    radii = np.full(5, p["PIN_RADIUS_WHEEL"]) if radii is None else radii
    rest = p["N_LINKS"] * p["PITCH"]

    def state(shift: float) -> tuple[float, float, float]:
        length, d = belt_length(_circles(p, wheels, radii, p["IDLER_X"] - shift))
        pull = d[-1, 0] - d[-2, 0]  # span leaving the idler minus span arriving at it
        spring = p["TENSIONER_PRELOAD"] - p["K_TENSIONER"] * shift
        return length, pull, spring

    def residual(shift: float) -> float:  # loop stretch from the tension the spring holds
        length, pull, spring = state(shift)
        return length - rest * (1.0 + spring / pull / p["LINK_EA"])

    shift = brentq(residual, -0.2, p["TENSIONER_PRELOAD"] / p["K_TENSIONER"], xtol=1e-15)
    length, pull, spring = state(shift)
    return {"tension": spring / pull, "idler_shift": shift, "spring_force": spring, "pull": pull,
            "length": length,
            "free_length": p["TENSIONER_LENGTH"] + p["TENSIONER_PRELOAD"] / p["K_TENSIONER"]}


# ------------------------------------------------------------------------------------ suspension
def _design(p: dict) -> dict:
    """Design positions (chassis frame): wheel centres, pivots, arm centres, spring ends."""
    wheel = np.column_stack([p["WHEEL_X"], np.full(5, p["WHEEL_Z"])])
    pivot = wheel + np.asarray(p["ARM_PIVOT"])
    arm = pivot + p["ARM_COM_FRACTION"] * (wheel - pivot)
    attach = pivot + p["SPRING_LEVER"] / p["ARM_PIVOT"][0] * (wheel - pivot)
    anchor = attach + [0.0, p["SPRING_LENGTH"]]
    return {"wheel": wheel, "pivot": pivot, "arm": arm, "attach": attach, "anchor": anchor}


def _sprung(p: dict) -> list[tuple[float, np.ndarray]]:
    """(mass, design position) of what the chassis carries: chassis, sprocket, idler, hanging
    links (half at the sprocket, half at the idler)."""
    hanging = (p["N_LINKS"] - p["GROUND_LINKS"]) * p["LINK_MASS"]
    return [(p["CHASSIS_MASS"], np.asarray(p["CHASSIS_COM"], dtype=float)),
            (p["SPROCKET_MASS"] + hanging / 2, np.zeros(2)),
            (p["IDLER_MASS"] + hanging / 2, np.array([p["IDLER_X"], p["IDLER_Z"]]))]


def _pose(p: dict, x: np.ndarray) -> dict:
    """Global positions for ``x = (dz, θ, α_1..α_5)``; wheel loads from the series springs."""
    d = _design(p)
    rc, lift = _rot(x[1]), np.array([0.0, x[0]])
    out = {k: v @ rc.T + lift for k, v in d.items()}
    for k in ("wheel", "arm", "attach"):  # arm points turn by α_i about the pivot
        rel = np.einsum("kij,kj->ki", np.stack([_rot(a) for a in x[2:]]), out[k] - out["pivot"])
        out[k] = out["pivot"] + rel
    drop = d["wheel"][:, 1] - out["wheel"][:, 1]
    link_weight = p["GROUND_LINKS_PER_WHEEL"] * p["LINK_MASS"] * p["G"]
    k_wheel = p["WHEEL_LINK_CONTACTS"] * p["K_CONTACT"]
    k_ground = p["GROUND_LINKS_PER_WHEEL"] * p["K_CONTACT"]
    out["load"] = np.maximum(drop - link_weight / k_ground, 0.0) / (1 / k_wheel + 1 / k_ground)
    s = out["attach"] - out["anchor"]
    length = np.linalg.norm(s, axis=1)
    out["spring_force"] = p["K_SUSPENSION"] * (p["SPRING_LENGTH"] - length)  # > 0: compressed
    out["spring_vector"] = out["spring_force"][:, None] * s / length[:, None]  # on the arm
    return out


def _belt_forces(p: dict, tension: float, theta: float) -> dict:
    """Tension forces (global) on sprocket, wheels 1..5 and idler: ``T (t_out − t_in)``."""
    d = _design(p)
    _, dirs = belt_length(_circles(p, d["wheel"], np.full(5, p["PIN_RADIUS_WHEEL"]),
                                   p["IDLER_X"]))
    f = tension * (dirs - np.roll(dirs, 1, axis=0)) @ _rot(theta).T
    return {"sprocket": f[0], "wheels": f[1:6], "idler": f[6]}


def _residual(p: dict, x: np.ndarray, tension: float) -> np.ndarray:
    """Arm moments about their pivots (5) and the whole vehicle's vertical force and moment."""
    q = _pose(p, x)
    g = p["G"]
    belt = _belt_forces(p, tension, x[1])
    up = np.column_stack([np.zeros(5), q["load"]])
    weight_w = np.array([0.0, -p["WHEEL_MASS"] * g])
    weight_a = np.array([0.0, -p["ARM_MASS"] * g])
    r_w, r_a, r_s = (q[k] - q["pivot"] for k in ("wheel", "arm", "attach"))
    arms = (_cross(r_w, up + weight_w + belt["wheels"]) + _cross(r_a, weight_a)
            + _cross(r_s, q["spring_vector"]))
    sprung = [(m, pos @ _rot(x[1]).T + [0.0, x[0]]) for m, pos in _sprung(p)]
    masses = [(p["WHEEL_MASS"], w) for w in q["wheel"]] + [(p["ARM_MASS"], a) for a in q["arm"]]
    total = sum(m for m, _ in sprung + masses) * g
    moment = (np.sum(q["wheel"][:, 0] * q["load"])
              - g * sum(m * pos[0] for m, pos in sprung + masses))
    return np.concatenate([arms / (total * p["ARM_PIVOT"][0]),
                           [(q["load"].sum() - total) / total, moment / total]])


def _start(p: dict) -> np.ndarray:
    """Small-deflection estimate of ``(dz, θ, α_i)``: every wheel loaded (the contact law has a
    kink at lift-off, so the solver must start in contact)."""
    g, a = p["G"], p["ARM_PIVOT"][0]
    w = (sum(m for m, _ in _sprung(p)) / 5 + p["WHEEL_MASS"] + p["ARM_MASS"]) * g
    contact = w / (p["WHEEL_LINK_CONTACTS"] * p["K_CONTACT"]) + w / (
        p["GROUND_LINKS_PER_WHEEL"] * p["K_CONTACT"])
    susp = (a / p["SPRING_LEVER"]) ** 2 * w / p["K_SUSPENSION"]
    return np.array([-(contact + susp), 0.0] + [-susp / a] * 5)


def settlement(params: dict | None = None, tension: float = 0.0) -> dict:
    """Static equilibrium of the half vehicle for a given track tension (N).

    Returns
    -------
    dict
        ``settlement`` (m, chassis centre of mass downward), ``dz`` (m, sprocket axis),
        ``pitch`` (rad, nose up), ``arm_angles`` (5,) rad relative to the chassis
        (counter-clockwise in the x–z view, i.e. negative = wheel up), ``spring_forces`` (5,)
        N (compression), ``wheel_loads`` (5,) N (wheel–link contact), ``weight`` N (what
        the wheels carry), ``wheel_drop`` (5,) m, ``pose`` (all global positions),
        ``tension`` N, ``residual`` (largest scaled equation residual).
    """
    p = DEFAULTS | (params or {})
    x, info, ok, msg = fsolve(lambda v: _residual(p, v, tension), _start(p), full_output=True,
                              xtol=1e-13)
    if ok != 1:
        raise RuntimeError(f"static equilibrium not found: {msg}")
    q = _pose(p, x)
    com = np.asarray(p["CHASSIS_COM"])
    com_new = com @ _rot(x[1]).T + [0.0, x[0]]
    masses = [m for m, _ in _sprung(p)] + [p["WHEEL_MASS"], p["ARM_MASS"]] * 5
    return {"settlement": float(com[1] - com_new[1]), "dz": float(x[0]), "pitch": float(x[1]),
            "arm_angles": x[2:], "spring_forces": q["spring_force"], "wheel_loads": q["load"],
            "weight": sum(masses) * p["G"], "wheel_drop": _design(p)["wheel"][:, 1]
            - q["wheel"][:, 1], "pose": q, "tension": tension,
            "residual": float(np.abs(_residual(p, x, tension)).max())}


def static_equilibrium(params: dict | None = None, iterations: int = 20) -> dict:
    """Settlement and track tension together (fixed point; tension from the settled wheels).

    Returns ``{"settlement": settlement(...), "tension": track_tension(...), "free": the
    settlement without tension, "design_tension": track_tension at the design geometry}``.
    """
    p = DEFAULTS | (params or {})
    design = track_tension(p)
    free = settlement(p, 0.0)
    t, s, tt = design["tension"], None, design
    for _ in range(iterations):
        s = settlement(p, t)
        rc = _rot(-s["pitch"])
        wheels = (s["pose"]["wheel"] - [0.0, s["dz"]]) @ rc.T  # back to the chassis frame
        k_wheel = p["WHEEL_LINK_CONTACTS"] * p["K_CONTACT"]
        tt = track_tension(p, wheels, p["PIN_RADIUS_WHEEL"] - s["wheel_loads"] / k_wheel)
        if abs(tt["tension"] - t) <= 1e-9 * max(abs(t), 1.0):
            break
        t = tt["tension"]
    return {"settlement": s, "tension": tt, "free": free, "design_tension": design}
