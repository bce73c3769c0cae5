"""Quasi-static half vehicle (one track) of the thesis APC: settlement, suspension, track tension.

Written from the parameter sheet (shared/reference/tracked-vehicle.md) and the declared scene
geometry (docs/vehicle.md §1–4) alone: no ``icada`` or ``solver`` import. Planar, x forward, z up,
origin at the sprocket axis in the design (CAD) configuration, in which every spring is at its
free length except the tensioner (preloaded) and every contact just touches. Gravity then
settles the vehicle to the equilibrium found here.

Vehicle (minimal coordinates): the chassis with sprocket and idler fixed to it (vertical
displacement ``dz`` of the sprocket axis and pitch ``θ``, counter-clockwise in the (x, z) view =
nose up; x is not loaded: chassis x = 0), five road arms turning by ``α_i`` about pivots on the
chassis, each carrying its road wheel. A vertical linear spring joins each arm (at
``SPRING_LEVER`` behind the pivot) to the chassis.

Bottom span (the chain): the pins of the loop at t = 0 are the pin line cut at ``N_LINKS``
points of equal arc length, starting where the top span meets the sprocket (the scene's
``icada convert --links``; recomputed here from :func:`belt_length`'s own geometry, equal to
the mesh's pins to 1e-9 m in the test). The chain modelled is every pin on the straight bottom
span (pins 10–27, 18 pins) plus one beyond each end (pin 9 on wheel 1's wrap, pin 28 just past
wheel 5's wrap on the rear span): 20 pins, 19 straight rigid links of 18.02 kg, pinned and
moment-free, replacing the earlier one-link-per-wheel springs. Choices:

* pin x fixed at the t = 0 values (chassis x = 0, ``PIN_SHIFT`` moves the chain against the
  wheels), pin heights unknown; the link length then changes at second order (0.4 % at most
  settled with the tension, 1.8 % without it): the chain is not held inextensible; the wheels
  move 17–19 mm rearwards with the arms, over the fixed pins;
* ground: the scene's pressure law on the link's centre line, ``p = K_GROUND_PRESSURE δ`` over
  the shoe width, ``δ`` the depth below the bottom pin line (the scene's ground plane is half a
  link height below it with the same offset), integrated exactly (δ linear along a link,
  unilateral: split at the zero crossing); one flat link is Table II's 2e6 N/m;
* wheels: the scene's pressure law ``p = K_WHEEL_PRESSURE (R − ρ)`` on the link's centre line,
  ``ρ`` the distance from the wheel centre, ``R`` the pin-line radius 0.345 m, radial
  (frictionless), unilateral, integrated exactly along each straight link (closed forms in
  ``_wheel_on_links``); a straight level link under a wheel carries ``k_p w (4/3) √(2R) δ^{3/2}``
  to O(δ/R) (``K_WHEEL_PRESSURE`` = the scene's secant match at 15 kN, docs/vehicle.md §4.3);
* a wheel's horizontal pressure on a link is held by the ground's friction under that link (at
  its middle): with the pin x fixed it must not travel along the chain as a compression;
* each link's weight at its middle; the links neither on the chain nor on the top span
  (≈ 19) hang where they lie on the design loop (``_off_chain``): the sprocket's and idler's
  wraps on them, the front span (sprocket → wheel 1, 4.4 links) half on the sprocket and half on
  wheel 1 with the 0.2 links of wheel 1's wrap before the chain's first pin, the rear span beyond
  the chain's last pin (4.2 links) half on that pin and half on the idler — a taut heavy span's
  statics to first order, as for the top span; the shares on the wheels and the chain bypass the
  springs (4.5 links, 0.80 kN), the rest is sprung;
* the tension: the chain's ends are pulled by the loop tension ``T`` along the pin line's t = 0
  travel direction at the end pins (the wrapped chain beyond leaves along it), rotated with the
  chassis; the force travels pin to pin through the links' equilibrium, so at each pin the
  tension's vertical component follows from the link angles (the chain's geometric stiffness).
  The first end's force is imposed fully, the last end's vertically: the horizontal mismatch
  is ground friction (``friction``, −0.35 kN settled);
* the wrapped chain's pressure on wheels 1 and 5 (and the sprocket and idler) is the belt's
  ``T (t_out − t_in)`` with the chain's end directions replacing the bottom span; it acts at
  the wheel centre (radial pressure), as do the wheels' pressures on the chain.

Top span (``top_span``, ``TOP_SPAN = "wheels"``): the span from the idler's top to the
sprocket's top does not hang free. A 3.96 m span of ``w = 1166 N/m`` at 6–8 kN would sag
``w L² / (8 T)`` ≈ 0.3 m, but the settled wheels' pin-line tops lie only 30–100 mm below the
sprocket–idler tangent (chassis frame), so the span rests on them (docs/vehicle.md §4.7: the
scene's does). Modelled as a heavy belt over point supports at the wheels' pin-line tops, to
first order in the slopes: straight chords between the circles' upper tangent points carry the
loop tension ``T``; each chord's weight goes half to each end circle (the sagging string's end
slopes are the chord's ∓ ``w L / (2T)``, so this *is* the parabola's statics); a wheel is a
support while the span pushes it down (``T (t_out − t_in)`` + its weight share), the wheel
pulled up most is dropped and the rest recomputed (zero force = the parabola just touches its
top). Choices:

* the forces act at the circles' centres (radial, frictionless pressure); on a wheel they act on
  the wheel, hence on the ground through the wheel's pressure on the bottom chain: the span's
  weight there bypasses the springs; the part on sprocket and idler is the chassis's;
* the tension's path is idler → the contact wheels' tops → sprocket, replacing the design's
  straight top span in ``_belt_forces`` (the tension's direction at sprocket, idler and wheels);
* the wheels' tops at the full pin-line radius (the span's pressure, < 1 kN, sinks a wheel
  ≈ 1 mm into it: neglected), the idler at its design x (as the other belt directions);
* the loop path for the tension (``track_tension(..., tension=T)``) runs over the same tops and
  adds the chords' sag ``Σ (w⊥)² L³ / (24 T²)`` (3.4 mm at 7.7 kN, most on the 1.34 m rise
  from wheel 2 to the sprocket; the other spans' sag and the bottom chain's rocking are not in
  the path, as before); the contact wheels are decided at the statics' tension (the fixed
  point makes the two agree);
* ``TOP_SPAN = "hanging"`` is the earlier model (its links on sprocket and idler, the tension
  along the straight tangent): what the model returns when the span is lifted off every wheel.

Settled with the declared geometry the span rests on wheels 2–5 (0.57, 0.78, 0.77, 0.50 kN);
it misses wheel 1, 17 mm below the string's rise from wheel 2 to the sprocket.

Equations: five arm moments about their pivots, the vehicle's vertical force and moment (the
chain's and belt's forces at the body centres), each link's moment about its first pin (its
first pin's force propagated from the first end by the links' force balance), the last end's
vertical force. Unknowns: ``dz``, ``θ``, ``α_1..α_5``, the 20 pin heights. Solved with ``fsolve``
from the small-deflection estimate. Pinned rigid links on an elastic bed rock: a link pressed
near one end tips up at the other (settled pin heights −9.9 … +5.9 mm about the ground line;
−10.0 … +20.3 mm without the tension, which flattens them).

Track tension: one tension T around the loop (frictionless wheels, no sprocket torque), the loop
is ``N_LINKS × PITCH × (1 + T / EA)`` long on the belt path around the settled wheels (radius
reduced by each wheel's penetration into the chain; the sprocket's and the idler's by the pin
line's sink into them under T, ``_sinks``: the tooth law per wrapped pin, the belt law under
``T / R``), plus the length the bottom chain's rocking links take (``_rocking``); the idler
slides along x on the tensioner spring; settlement and tension are iterated to a fixed point.

Tags as in the sheet: [T] thesis, [F] public file (CH15 = Chrono M113 of 2015), [C] computed,
"chosen" = a choice of this model (docs/vehicle.md gives the reasons).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq, fsolve

__all__ = ["DEFAULTS", "belt_length", "loop_pins", "settlement", "static_equilibrium",
           "top_span", "track_tension"]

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
K_CONTACT = 2e6  # N/m per contact [T]: Table II, the scene's pressure laws are matched to it
K_TOOTH = 2e6  # N/m per pin in a tooth gap [T]: Table II's sprocket contact (the scene's teeth)
SHOE_WIDTH = 0.38  # m, [F] CH15 shoe: the width the scene's pressures act over
MATCH_LOAD = 15.0e3  # N, the scene's secant match of the wheel law (docs/vehicle.md §4.3)
K_GROUND_PRESSURE = K_CONTACT / (SHOE_WIDTH * PITCH)  # N/m³: one flat link = 2e6 N/m [C]
K_WHEEL_PRESSURE = K_CONTACT * (MATCH_LOAD / K_CONTACT) ** -0.5 / (
    SHOE_WIDTH * 4 / 3 * np.sqrt(2 * PIN_RADIUS_WHEEL))  # N/m³: 5.487e7, F = 2e6 δ at 15 kN [C]
K_TENSIONER = 1e6  # N/m, [T]
TENSIONER_PRELOAD = 2e4  # N at the design idler position, chosen: Chrono M113 [F]
TENSIONER_LENGTH = 0.75  # m, chosen: design length (Chrono's 0.75 m)
TOP_SPAN = "wheels"  # chosen: the top span rests on the wheel tops ("hanging": the earlier model,
#                     its links on sprocket and idler, kept for the lift-off limit and comparison)
PIN_SHIFT = 0.0  # m, chosen: the chain's pins where the scene has them at t = 0 (a shift along x
#                  is the chassis's fore-aft position relative to the chain: tests, sensitivity)

#: All inputs of :func:`static_equilibrium` (override any key).
DEFAULTS = {k: v for k, v in globals().items() if k.isupper() and k != "G"} | {"G": G}


def _rot(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def _cross(r: np.ndarray, f: np.ndarray) -> np.ndarray:
    """z-less planar moment ``r_x f_z − r_z f_x`` (counter-clockwise positive in the x–z view)."""
    return r[..., 0] * f[..., 1] - r[..., 1] * f[..., 0]


# ------------------------------------------------------------------------------------ the belt
def _belt(circles: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Touching-normal angle ``ψ`` of each span (span k leaves circle k towards k+1; the
    tangent point on circle k is ``c_k + r_k (cos ψ_k, sin ψ_k)``), span lengths, wraps (rad)."""
    c = np.asarray(circles, dtype=float)
    nxt = np.roll(c, -1, axis=0)
    dx, dz = nxt[:, 0] - c[:, 0], nxt[:, 1] - c[:, 1]
    dist = np.hypot(dx, dz)
    psi = np.arctan2(dz, dx) + np.arccos((c[:, 2] - nxt[:, 2]) / dist)  # left of travel
    span = np.sqrt(dist**2 - (c[:, 2] - nxt[:, 2]) ** 2)
    wrap = np.mod(np.roll(psi, 1) - psi, 2 * np.pi)  # clockwise from arriving to leaving normal
    wrap[wrap > 2 * np.pi - 1e-12] = 0.0
    return psi, span, wrap


def _hull(c: np.ndarray) -> np.ndarray:
    """Mask of the circles a weightless belt touches (the others would be wrapped backwards)."""
    keep = np.ones(len(c), dtype=bool)
    while True:
        back = np.flatnonzero(_belt(c[keep])[2] > np.pi)
        if not len(back):
            return keep
        keep[np.flatnonzero(keep)[back[0]]] = False


def belt_length(circles: np.ndarray) -> tuple[float, np.ndarray]:
    """Length of the belt (m) around circles ``(n, 3)`` rows (x, z, r) in clockwise order, and
    the unit direction ``(n, 2)`` of each span, span k leaving circle k towards circle k+1.
    A circle the belt would have to wrap backwards (it lies inside the hull of the others, e.g.
    a road wheel lifted off) is left out and its span direction is that of the span passing it."""
    c = np.asarray(circles, dtype=float)
    keep = _hull(c)
    psi, span, wrap = _belt(c[keep])
    d = np.column_stack([np.sin(psi), -np.cos(psi)])  # normal turned clockwise by 90°
    direction = d[np.cumsum(keep) - 1]  # a skipped circle takes the span arriving there
    return float(span.sum() + (c[keep, 2] * wrap).sum()), direction


def _circles(p: dict, wheels: np.ndarray, radii: np.ndarray, idler_x: float,
             sinks: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """Sprocket, wheels 1..5, idler as rows (x, z, r); ``sinks`` (m) lower the sprocket's and
    the idler's pin-line radii (:func:`_sinks`)."""
    rows = [(0.0, 0.0, p["PIN_RADIUS_SPROCKET"] - sinks[0])]
    rows += [(w[0], w[1], r) for w, r in zip(wheels, radii, strict=True)]
    rows.append((idler_x, p["IDLER_Z"], p["PIN_RADIUS_IDLER"] - sinks[1]))
    return np.array(rows)


def _sinks(p: dict, tension: float) -> tuple[float, float]:
    """How far (m) the loop tension presses the wrapped pin line into the sprocket and the idler,
    by the scene's contact laws: a wrapped link (a circular arc of one pitch, angle
    ``φ = PITCH / R_s``) pushes each pin into its tooth gap with ``2 T sin(φ/2)``, on the tooth
    law ``K_TOOTH`` per pin; on the idler the belt's radial pressure ``T / R`` per unit length
    meets the wheel law ``K_WHEEL_PRESSURE × SHOE_WIDTH`` per unit length and depth. The road
    wheels' sink is their penetration under the wheel loads (``static_equilibrium``)."""
    if tension <= 0.0:
        return 0.0, 0.0
    phi = p["PITCH"] / p["PIN_RADIUS_SPROCKET"]
    return (2.0 * tension * np.sin(phi / 2) / p["K_TOOTH"],
            tension / (p["PIN_RADIUS_IDLER"] * p["K_WHEEL_PRESSURE"] * p["SHOE_WIDTH"]))


def _design_circles(p: dict) -> np.ndarray:
    wheels = np.column_stack([p["WHEEL_X"], np.full(5, p["WHEEL_Z"])])
    return _circles(p, wheels, np.full(5, p["PIN_RADIUS_WHEEL"]), p["IDLER_X"])


def loop_pins(params: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The loop's pins at t = 0: the design pin line cut at ``N_LINKS`` points of equal arc
    length, the first where the top span meets the sprocket, in the direction of travel
    (clockwise in the x–z view), as ``icada convert --links`` cuts the CAD curve.

    Returns
    -------
    (N_LINKS, 2) float, (N_LINKS, 2) float
        Pin positions (m, chassis = global frame at t = 0) and the unit travel direction there.
    """
    p = DEFAULTS | (params or {})
    c = _design_circles(p)
    psi, span, wrap = _belt(c)
    n = len(c)
    lengths = np.column_stack([c[:, 2] * wrap, span]).ravel()  # arc k, then span k
    ends = np.cumsum(lengths)
    s = np.arange(p["N_LINKS"]) * ends[-1] / p["N_LINKS"]
    seg = np.minimum(np.searchsorted(ends, s, side="right"), 2 * n - 1)
    local = s - (ends[seg] - lengths[seg])
    k = seg // 2
    on_arc = seg % 2 == 0
    angle = np.where(on_arc, np.roll(psi, 1)[k] - local / c[k, 2], psi[k])
    normal = np.column_stack([np.cos(angle), np.sin(angle)])
    travel = np.column_stack([np.sin(angle), -np.cos(angle)])
    pos = c[k, :2] + c[k, 2:3] * normal + np.where(on_arc, 0.0, local)[:, None] * travel
    return pos, travel


def _chain_pins(p: dict) -> dict:
    """The chain of the bottom span: pins on the straight span (spans 1–4, wheels 1 → 5) plus
    one beyond each end; x of the pins, their t = 0 heights and the end travel directions."""
    pos, travel = loop_pins(p)
    c = _design_circles(p)
    psi, _, _ = _belt(c)
    foot = c[1, :2] + c[1, 2] * np.array([np.cos(psi[1]), np.sin(psi[1])])  # wheel 1 tangent
    on = (np.abs(pos[:, 1] - foot[1]) < 1e-9) & (pos[:, 0] <= foot[0] + 1e-12) & (
        pos[:, 0] >= p["WHEEL_X"][-1] - 1e-12)
    idx = np.arange(np.flatnonzero(on)[0] - 1, np.flatnonzero(on)[-1] + 2)
    return {"index": idx, "x": pos[idx, 0] + p["PIN_SHIFT"], "z": pos[idx, 1],
            "start": travel[idx[0]], "end": travel[idx[-1]], "ground": float(foot[1])}


def top_span(params: dict | None, wheels: np.ndarray, tension: float, idler_x: float | None = None,
             down: np.ndarray | None = None) -> dict:
    """The top span (idler top → sprocket top) as a heavy belt that rests on the wheel tops.

    Straight chords between the circles' tops (the belt's tangents on their upper side), the loop
    tension ``T`` along each; each chord's weight ``w L`` (``w = LINK_MASS g / PITCH``) half on
    each end circle, the part wrapped on a wheel on that wheel: the first-order statics of the
    sagging string (its end slopes are the chord's ∓ ``w L / (2 T)``). A wheel is a support if
    the span pushes it down (``T (t_out − t_in)`` + its weight share, along ``down``); the wheel
    that would be pulled up most is dropped and the rest recomputed (a support with zero force
    is where the string's parabola just touches the wheel's top). ``TOP_SPAN = "hanging"`` keeps
    no wheel and no weight (the links then hang on sprocket and idler through ``_sprung``).

    Parameters
    ----------
    wheels : (5, 2) float
        Wheel centres (m), chassis frame, wheel 1 first; pin-line radius ``PIN_RADIUS_WHEEL``.
    tension : float
        Loop tension (N).
    idler_x : float, optional
        Idler centre x (m, default ``IDLER_X``).
    down : (2,) float, optional
        Unit gravity direction in the chassis frame (default −z).

    Returns
    -------
    dict
        ``sprocket``, ``idler`` (2,) and ``wheels`` (5, 2): the span's forces (N, chassis frame,
        tension and weight; the circles' radial pressures, at their centres), ``contact`` (5,)
        bool, ``first`` / ``last`` (2,): the chord leaving the idler / arriving at the sprocket,
        ``chords`` (m,) m, ``length`` m (chords + wraps on the wheels), ``links`` (that in
        pitches; 0 when hanging), ``weight`` N, ``sag`` N² m: the chords' sag lengthens the span
        by ``sag / T²`` (``Σ (w⊥)² L³ / 24``, ``w⊥`` the weight across the chord).
    """
    p = DEFAULTS | (params or {})
    idler_x = p["IDLER_X"] if idler_x is None else idler_x
    down = np.array([0.0, -1.0]) if down is None else down
    if p["TOP_SPAN"] not in ("wheels", "hanging"):
        raise ValueError(f"TOP_SPAN must be 'wheels' or 'hanging', not {p['TOP_SPAN']!r}")
    wl = 0.0 if p["TOP_SPAN"] == "hanging" else p["LINK_MASS"] * p["G"] / p["PITCH"]
    r = p["PIN_RADIUS_WHEEL"]
    circles = np.vstack([[idler_x, p["IDLER_Z"], p["PIN_RADIUS_IDLER"]],
                         np.column_stack([wheels[::-1], np.full(5, r)]),
                         [0.0, 0.0, p["PIN_RADIUS_SPROCKET"]]])  # in the direction of travel
    keep = np.array([True] + [p["TOP_SPAN"] != "hanging"] * 5 + [True])
    while True:
        psi, span, wrap = _belt(circles[keep])
        d, chords = np.column_stack([np.sin(psi), -np.cos(psi)])[:-1], span[:-1]  # open chain
        wrap = np.where(wrap > np.pi, wrap - 2 * np.pi, wrap)[1:-1]  # signed, wheels only
        f = tension * (np.vstack([d, np.zeros(2)]) - np.vstack([np.zeros(2), d]))
        share = np.append(chords, 0.0) / 2 + np.insert(chords, 0, 0.0) / 2
        share[1:-1] += r * wrap
        f += wl * share[:, None] * down
        up = -(f[1:-1] @ down)
        if not len(up) or up.max() <= 0.0:
            break
        keep[np.flatnonzero(keep)[1 + int(np.argmax(up))]] = False
    on = np.zeros((7, 2))
    on[keep] = f
    length = chords.sum() + r * wrap.sum()
    return {"sprocket": on[-1], "idler": on[0], "wheels": on[5:0:-1], "contact": keep[5:0:-1],
            "first": d[0], "last": d[-1], "chords": chords, "length": length,
            "links": length / p["PITCH"] if wl else 0.0, "weight": wl * length,
            "sag": float(((wl * _cross(d, down)) ** 2 * chords**3).sum() / 24)}


def _loop(p: dict, wheels: np.ndarray, radii: np.ndarray, idler_x: float,
          top: dict | None, sinks: tuple[float, float] = (0.0, 0.0)) -> tuple[float, float]:
    """Loop path length (m, without the top span's sag) and the idler's x-pull per unit
    tension; ``top`` (:func:`top_span`) puts the top span over its contact wheels (at the full
    pin-line radius), ``None`` is the weightless belt (the convex hull)."""
    bottom = _circles(p, wheels, radii, idler_x, sinks)
    if top is None:
        length, d = belt_length(bottom)
        return length, d[-1, 0] - d[-2, 0]
    over = np.column_stack([wheels, np.full(5, p["PIN_RADIUS_WHEEL"])])[top["contact"]][::-1]
    c = np.vstack([bottom[_hull(bottom)], over])
    psi, span, wrap = _belt(c)
    n = len(c) - len(over)
    wrap[n:] = np.where(wrap[n:] > np.pi, wrap[n:] - 2 * np.pi, wrap[n:])  # the top: signed
    d = np.column_stack([np.sin(psi), -np.cos(psi)])
    return float(span.sum() + (c[:, 2] * wrap).sum()), d[n - 1, 0] - d[n - 2, 0]


def track_tension(params: dict | None = None, wheels=None, radii=None,
                  tension: float | None = None, rocking: float = 0.0) -> dict:
    """Tension of the loop with the idler on its tensioner (chassis frame).

    Parameters
    ----------
    wheels : (5, 2) float, optional
        Wheel centres in the chassis frame (default: the design positions).
    radii : (5,) float, optional
        Effective pin-line radii at the wheels (default: the design radius).
    tension : float, optional
        The statics' tension (N): it decides which wheels the top span rests on
        (:func:`top_span`) and how far the pin line sinks into the sprocket and the idler
        (:func:`_sinks`); the span's sag then lengthens the path at the tension solved for.
        Default: the weightless belt (the top span straight, no sag, no sinks).
    rocking : float, optional
        Length (m) the bottom chain's pins take beyond the straight run they replace
        (:func:`_rocking`): the loop path is that much longer.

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

    sinks = (0.0, 0.0) if tension is None else _sinks(p, tension)

    def state(shift: float) -> tuple[float, float, float]:
        top = None if tension is None else top_span(p, wheels, tension, p["IDLER_X"] - shift)
        length, pull = _loop(p, wheels, radii, p["IDLER_X"] - shift, top, sinks)  # out − in
        length += rocking
        spring = p["TENSIONER_PRELOAD"] - p["K_TENSIONER"] * shift
        if top is not None and spring > 0:  # the chords' sag at the tension the spring holds
            length += top["sag"] / (spring / pull) ** 2
        return length, pull, spring

    def residual(shift: float) -> float:  # loop stretch from the tension the spring holds
        length, pull, spring = state(shift)
        return length - rest * (1.0 + spring / pull / p["LINK_EA"])

    shift = brentq(residual, -0.2, p["TENSIONER_PRELOAD"] / p["K_TENSIONER"], xtol=1e-15)
    length, pull, spring = state(shift)
    return {"tension": spring / pull, "idler_shift": shift, "spring_force": spring, "pull": pull,
            "length": length,
            "free_length": p["TENSIONER_LENGTH"] + p["TENSIONER_PRELOAD"] / p["K_TENSIONER"]}




# ------------------------------------------------------------------------------------ the chain
def _wheel_on_links(a: np.ndarray, b: np.ndarray, centre: np.ndarray, radius: float):
    """Exact resultant of ``p = (R − ρ)_+`` (per unit ``k_p w``), radial, from a circle on the
    straight segments ``a → b`` ``(n, 2)``: force on each segment ``(n, 2)`` and its moment about
    ``a`` ``(n,)``. With ``u`` along the segment from the foot of the centre, ``d`` the centre's
    distance from the line and ``ρ = √(d² + u²)``: ∫(R − ρ)/ρ du = R asinh(u/d) − u (the normal
    part, × d) and ∫(R − ρ) u/ρ du = R ρ − u²/2 (the tangential part and the normal moment)."""
    ab = b - a
    length = np.linalg.norm(ab, axis=-1)
    t = ab / length[..., None]
    n = np.stack([-t[..., 1], t[..., 0]], axis=-1)  # left normal, t × n = +1
    rel = centre - a
    uc, dn = np.sum(rel * t, axis=-1), np.sum(rel * n, axis=-1)
    d = np.abs(dn)
    h = np.sqrt(np.maximum(radius**2 - d**2, 0.0))
    lo, hi = np.clip(-uc, -h, h), np.clip(length - uc, -h, h)

    def normal(u):
        return radius * np.arcsinh(u / d) - u

    def tangential(u):
        return radius * np.sqrt(d**2 + u**2) - u**2 / 2

    fn = -np.sign(dn) * d * (normal(hi) - normal(lo))  # pushes the link away from the centre
    ft = tangential(hi) - tangential(lo)
    moment = uc * fn - np.sign(dn) * d * ft
    return ft[..., None] * t + fn[..., None] * n, moment


def _ground_on_links(a: np.ndarray, b: np.ndarray, ground: float):
    """Exact resultant of ``p = (ground − z)_+`` (per unit ``k_p w``) on the straight segments
    ``a → b`` ``(n, 2)``, z linear along each: the upward force ``(n,)`` and its moment about ``a``
    ``(n,)``; a segment crossing the ground level is integrated over its part below."""
    length = np.linalg.norm(b - a, axis=-1)
    da, db = ground - a[:, 1], ground - b[:, 1]
    cross = np.divide(da, da - db, out=np.zeros_like(da), where=da != db)
    full = (da >= 0) & (db >= 0)
    first = (da > 0) & (db < 0)
    last = (da < 0) & (db > 0)
    s0 = cross * length  # the zero crossing along the segment
    force = np.where(full, length * (da + db) / 2, 0.0) + np.where(first, da * s0 / 2, 0.0) + \
        np.where(last, db * (length - s0) / 2, 0.0)
    first_moment = (np.where(full, length**2 * (da + 2 * db) / 6, 0.0)
                    + np.where(first, da * s0**2 / 6, 0.0)
                    + np.where(last, db * (length - s0) / 2 * (length - (length - s0) / 3), 0.0))
    return force, first_moment * (b[:, 0] - a[:, 0]) / length


def _chain_forces(p: dict, z: np.ndarray, x: np.ndarray, wheels: np.ndarray,
                  pulls: tuple[np.ndarray, np.ndarray], ground: float) -> dict:
    """Statics of the chain with pin heights ``z`` ``(m,)`` at pin x ``(m,)`` under wheels
    ``(nw, 2)`` of pin-line radius ``PIN_RADIUS_WHEEL``; ``pulls`` = (force on the first pin,
    force on the last pin) from the chain beyond its ends.

    Returns the residuals (each link's moment about its first pin, N m; the last end's vertical
    force, N: its horizontal part is left to the ground's friction), the force ``pin``
    ``(m, 2)`` each link receives at its first pin from the part before it, the wheels' forces
    on the links ``(nw, 2)``, the ground's per link ``(m − 1,)``, the friction per link."""
    pts = np.column_stack([x, z])
    a, b = pts[:-1], pts[1:]
    kw = p["K_WHEEL_PRESSURE"] * p["SHOE_WIDTH"]
    fw, mw = _wheel_on_links(a[None], b[None], wheels[:, None, :], p["PIN_RADIUS_WHEEL"])
    fg, mg = _ground_on_links(a, b, ground)
    fg, mg = p["K_GROUND_PRESSURE"] * p["SHOE_WIDTH"] * fg, p["K_GROUND_PRESSURE"] * p[
        "SHOE_WIDTH"] * mg
    weight = p["LINK_MASS"] * p["G"]
    ext = kw * fw.sum(axis=0) + np.column_stack([np.zeros(len(a)), fg - weight])
    # the wheels' horizontal pressure on a link is held by the ground's friction under it (at
    # the link's middle): with pin x fixed it must not reach the next links as compression
    friction = -ext[:, 0]
    ext[:, 0] = 0.0
    moment = (kw * mw.sum(axis=0) + mg - weight * (b[:, 0] - a[:, 0]) / 2
              - (b[:, 1] - a[:, 1]) / 2 * friction)
    pin = pulls[0] + np.vstack([np.zeros(2), np.cumsum(ext, axis=0)])  # link j gets pin[j]
    # link j: pin[j] at a_j, −pin[j+1] at b_j (the next link receives pin[j+1] there)
    res = np.append(moment - _cross(b - a, pin[1:]), -pin[-1, 1] - pulls[1][1])
    return {"residual": res, "pin": pin, "wheels": kw * fw.sum(axis=1), "ground": fg,
            "friction": friction, "pins": pts, "moment": moment}


# ------------------------------------------------------------------------------------ suspension
def _design(p: dict) -> dict:
    """Design positions (chassis frame): wheel centres, pivots, arm centres, spring ends."""
    wheel = np.column_stack([p["WHEEL_X"], np.full(5, p["WHEEL_Z"])])
    pivot = wheel + np.asarray(p["ARM_PIVOT"])
    arm = pivot + p["ARM_COM_FRACTION"] * (wheel - pivot)
    attach = pivot + p["SPRING_LEVER"] / p["ARM_PIVOT"][0] * (wheel - pivot)
    anchor = attach + [0.0, p["SPRING_LENGTH"]]
    return {"wheel": wheel, "pivot": pivot, "arm": arm, "attach": attach, "anchor": anchor}


def _off_chain(p: dict, chain: dict, top_links: float = 0.0) -> dict:
    """Where the links neither on the chain nor on the top span hang (kg), from the design loop:
    the sprocket's and idler's wraps on them; a free span between a circle and the next circle
    or the chain's end pin (a taut heavy string to first order: its weight half on each end),
    so the front span half on the sprocket and half on wheel 1 (or on the chain's first pin if
    that lies on the span), the rear span half on the idler and half on wheel 5 or the chain's
    last pin; a wheel's wrap off the chain on that wheel. What the top span's own polygon leaves
    over (it runs over the wheel tops, not along the design tangent; ≈ 0.2 links) goes half to
    the sprocket, half to the idler, as all of the top span does with ``TOP_SPAN = "hanging"``.

    Returns kg on ``sprocket``, ``idler``, ``wheel1``, ``wheel5`` and on the chain's ``start``
    and ``end`` pins.
    """
    c = _design_circles(p)
    _, span, wrap = _belt(c)
    arc = c[:, 2] * wrap
    step = (arc.sum() + span.sum()) / p["N_LINKS"]  # the pins' spacing (loop_pins)
    first, last = chain["index"][0] * step, chain["index"][-1] * step  # arc length of the ends
    meets1 = arc[0] + span[0]  # the front span meets wheel 1
    leaves5 = meets1 + arc[1] + span[1:5].sum() + arc[5]  # the rear span leaves wheel 5
    if not (arc[0] < first <= meets1 + arc[1] and leaves5 - arc[5] <= last < leaves5 + span[5]):
        raise ValueError("the chain must start on the front span or wheel 1's wrap and end on "
                         "wheel 5's wrap or the rear span")
    kg = p["LINK_MASS"] / p["PITCH"]
    front = min(first, meets1) - arc[0]  # the free chord from the sprocket
    rear = leaves5 + span[5] - max(last, leaves5)  # the free chord to the idler
    on = {"sprocket": kg * (arc[0] + front / 2), "idler": kg * (rear / 2 + arc[6]),
          "wheel1": kg * (max(first - meets1, 0.0) + (front / 2 if first >= meets1 else 0.0)),
          "start": kg * front / 2 if first < meets1 else 0.0,
          "wheel5": kg * (max(leaves5 - last, 0.0) + (rear / 2 if last <= leaves5 else 0.0)),
          "end": kg * rear / 2 if last > leaves5 else 0.0}
    rest = (p["N_LINKS"] - (len(chain["x"]) - 1) - top_links) * p["LINK_MASS"] - sum(on.values())
    on["sprocket"] += rest / 2
    on["idler"] += rest / 2
    return on


def _sprung(p: dict, chain: dict, top_links: float = 0.0) -> list[tuple[float, np.ndarray]]:
    """(mass, design position) of what the chassis carries: chassis, sprocket and idler with the
    links that hang on them (:func:`_off_chain`)."""
    on = _off_chain(p, chain, top_links)
    return [(p["CHASSIS_MASS"], np.asarray(p["CHASSIS_COM"], dtype=float)),
            (p["SPROCKET_MASS"] + on["sprocket"], np.zeros(2)),
            (p["IDLER_MASS"] + on["idler"], np.array([p["IDLER_X"], p["IDLER_Z"]]))]


def _pose(p: dict, x: np.ndarray) -> dict:
    """Global positions for ``x = (dz, θ, α_1..α_5)`` (chassis x = 0) and the spring forces."""
    d = _design(p)
    rc, lift = _rot(x[1]), np.array([0.0, x[0]])
    out = {k: v @ rc.T + lift for k, v in d.items()}
    for k in ("wheel", "arm", "attach"):  # arm points turn by α_i about the pivot
        rel = np.einsum("kij,kj->ki", np.stack([_rot(a) for a in x[2:7]]), out[k] - out["pivot"])
        out[k] = out["pivot"] + rel
    out["sprocket"] = lift.copy()
    out["idler"] = np.array([p["IDLER_X"], p["IDLER_Z"]]) @ rc.T + lift
    s = out["attach"] - out["anchor"]
    length = np.linalg.norm(s, axis=1)
    out["spring_force"] = p["K_SUSPENSION"] * (p["SPRING_LENGTH"] - length)  # > 0: compressed
    out["spring_vector"] = out["spring_force"][:, None] * s / length[:, None]  # on the arm
    return out


def _belt_forces(p: dict, tension: float, theta: float, chain: dict | None = None,
                 top: dict | None = None) -> dict:
    """Tension forces (global) on sprocket, wheels 1..5 and idler, ``T (t_out − t_in)`` with the
    design span directions. With ``chain`` the bottom span is replaced by the chain's ends:
    wheel 1 turns the belt into the chain's first travel direction, wheel 5 out of its last.
    With ``top`` (:func:`top_span`, chassis frame) the top span is replaced by its forces."""
    _, dirs = belt_length(_design_circles(p))
    dirs_in, dirs_out = np.roll(dirs, 1, axis=0), dirs.copy()
    if chain is not None:
        dirs_out[1], dirs_in[5] = chain["start"], chain["end"]
    f = tension * (dirs_out - dirs_in)
    if top is not None:
        dirs_in[0] = dirs_out[6] = 0.0
        f = tension * (dirs_out - dirs_in) + np.vstack([top["sprocket"], top["wheels"],
                                                        top["idler"]])
    f = f @ _rot(theta).T
    return {"sprocket": f[0], "wheels": f[1:6], "idler": f[6]}


def _state(p: dict, x: np.ndarray, tension: float, chain: dict) -> dict:
    """Pose, chain statics and the forces on the vehicle for ``x = (dz, θ, α_i, pin z)``."""
    q = _pose(p, x)
    rc = _rot(x[1])
    q["off"] = off = _off_chain(p, chain)  # the top span's links do not change these shares
    pulls = (-tension * chain["start"] @ rc.T - [0.0, off["start"] * p["G"]],
             tension * chain["end"] @ rc.T - [0.0, off["end"] * p["G"]])
    c = _chain_forces(p, x[7:], chain["x"], q["wheel"], pulls, chain["ground"])
    q["chain"] = c
    wheels = (q["wheel"] - [0.0, x[0]]) @ rc  # chassis frame
    q["top"] = top_span(p, wheels, tension, down=np.array([0.0, -1.0]) @ rc)
    q["belt"] = _belt_forces(p, tension, x[1], chain, q["top"])
    q["on_wheels"] = -c["wheels"] + q["belt"]["wheels"]  # chain, wrapped belt, top span: centres
    q["on_wheels"][[0, 4], 1] -= np.array([off["wheel1"], off["wheel5"]]) * p["G"]  # at centres
    return q


def _residual(p: dict, x: np.ndarray, tension: float, chain: dict) -> np.ndarray:
    """Arm moments about their pivots (5), the vehicle's vertical force and moment, the chain's
    link moments and its last end's vertical force, scaled by a wheel load (× a lever)."""
    q = _state(p, x, tension, chain)
    g = p["G"]
    weight_w = np.array([0.0, -p["WHEEL_MASS"] * g])
    weight_a = np.array([0.0, -p["ARM_MASS"] * g])
    r_w, r_a, r_s = (q[k] - q["pivot"] for k in ("wheel", "arm", "attach"))
    arms = (_cross(r_w, q["on_wheels"] + weight_w) + _cross(r_a, weight_a)
            + _cross(r_s, q["spring_vector"]))
    sprung = [(m, pos @ _rot(x[1]).T + [0.0, x[0]])
              for m, pos in _sprung(p, chain, q["top"]["links"])]
    masses = [(p["WHEEL_MASS"], w) for w in q["wheel"]] + [(p["ARM_MASS"], a) for a in q["arm"]]
    total = sum(m for m, _ in sprung + masses) * g
    belt = q["belt"]
    up = q["on_wheels"][:, 1].sum() + belt["sprocket"][1] + belt["idler"][1]
    moment = (_cross(q["wheel"], q["on_wheels"]).sum() + _cross(q["sprocket"], belt["sprocket"])
              + _cross(q["idler"], belt["idler"]) - g * sum(m * pos[0] for m, pos in sprung
                                                               + masses))
    scale = total / 5
    return np.concatenate([arms / (scale * p["ARM_PIVOT"][0]), [(up - total) / scale,
                           moment / (scale * p["PITCH"])], q["chain"]["residual"]
                           / (scale * p["PITCH"])])


def _start(p: dict, chain: dict) -> np.ndarray:
    """Small-deflection estimate of ``(dz, θ, α_i, pin z)``: every wheel loaded (the contact
    laws have kinks at lift-off, so the solver must start in contact), the wheel's secant law
    in series with about two links of ground, the span's pins sunk by the latter."""
    g, a = p["G"], p["ARM_PIVOT"][0]
    w = (sum(m for m, _ in _sprung(p, chain)) / 5 + p["WHEEL_MASS"]
         + p["ARM_MASS"]) * g
    ground = w / (2 * p["K_GROUND_PRESSURE"] * p["SHOE_WIDTH"] * p["PITCH"])
    contact = w / p["K_CONTACT"] + ground
    susp = (a / p["SPRING_LEVER"]) ** 2 * w / p["K_SUSPENSION"]
    pins = chain["z"] - np.where(chain["z"] <= chain["ground"] + 1e-12, ground, 0.0)
    return np.concatenate([[-(contact + susp), 0.0], [-susp / a] * 5, pins])


def settlement(params: dict | None = None, tension: float = 0.0) -> dict:
    """Static equilibrium of the half vehicle on the chain for a given track tension (N).

    Returns
    -------
    dict
        ``settlement`` (m, chassis centre of mass downward), ``dz`` (m, sprocket axis),
        ``pitch`` (rad, nose up), ``arm_angles`` (5,) rad relative to the chassis
        (counter-clockwise in the x–z view, i.e. negative = wheel up), ``spring_forces`` (5,)
        N (compression), ``wheel_loads`` (5,) N (each wheel's downward push on the chain),
        ``wheel_forces`` (5, 2) N (chain, wrapped belt and top span on each wheel, at its
        centre), ``top_loads`` (5,) N (the top span's downward push on each wheel),
        ``penetration`` (5,) m (wheel circle into the chain's centre line), ``weight`` N (the
        whole half vehicle with its 64 links), ``ground`` N (the ground's force),
        ``wheel_drop`` (5,) m, ``pose`` (global positions; ``pose["chain"]``: ``pins`` (20, 2),
        ``pin`` forces (20, 2), ``ground`` per link (19,); ``pose["top"]``: :func:`top_span`),
        ``chain`` (the pins' indices, x, t = 0 heights, end directions), ``friction`` N
        (horizontal force the ground must add to close the chain's balance), ``tension`` N,
        ``residual`` (largest scaled residual).
    """
    p = DEFAULTS | (params or {})
    chain = _chain_pins(p)
    x, info, ok, msg = fsolve(lambda v: _residual(p, v, tension, chain), _start(p, chain),
                              full_output=True, xtol=1e-13)
    if ok != 1:
        raise RuntimeError(f"static equilibrium not found: {msg}")
    q = _state(p, x, tension, chain)
    c = q["chain"]
    com = np.asarray(p["CHASSIS_COM"])
    com_new = com @ _rot(x[1]).T + [0.0, x[0]]
    beyond = -c["pin"][-1] - tension * chain["end"] @ _rot(x[1]).T + [
        0.0, q["off"]["end"] * p["G"]]  # vertical part: 0
    pen = np.array([p["PIN_RADIUS_WHEEL"] - _distance(c["pins"], w) for w in q["wheel"]])
    return {"settlement": float(com[1] - com_new[1]), "dz": float(x[0]), "pitch": float(x[1]),
            "arm_angles": x[2:7], "spring_forces": q["spring_force"],
            "wheel_loads": -c["wheels"][:, 1], "wheel_forces": q["on_wheels"],
            "top_loads": -(q["top"]["wheels"] @ _rot(x[1]).T)[:, 1],
            "penetration": pen, "ground": float(c["ground"].sum()),
            "weight": (p["CHASSIS_MASS"] + p["SPROCKET_MASS"] + p["IDLER_MASS"] + p["N_LINKS"]
                       * p["LINK_MASS"] + 5 * (p["WHEEL_MASS"] + p["ARM_MASS"])) * p["G"],
            "wheel_drop": _design(p)["wheel"][:, 1] - q["wheel"][:, 1], "pose": q,
            "chain": chain, "friction": float(beyond[0] + c["friction"].sum()),
            "tension": tension,
            "residual": float(np.abs(_residual(p, x, tension, chain)).max())}


def _distance(pins: np.ndarray, centre: np.ndarray) -> float:
    """Distance (m) from a point to the polyline through ``pins`` ``(m, 2)``."""
    a, ab = pins[:-1], np.diff(pins, axis=0)
    u = np.clip(np.sum((centre - a) * ab, axis=1) / np.sum(ab * ab, axis=1), 0.0, 1.0)
    return float(np.linalg.norm(a + u[:, None] * ab - centre, axis=1).min())


def _rocking(s: dict) -> float:
    """Length (m) the settled chain's pins take beyond their straight run: the polyline through
    the pins less its horizontal extent, less the same at t = 0 (where the end pins lie on the
    wraps of wheels 1 and 5, which the belt path already counts). Rigid links rocking on the
    bed: a link tilted by α covers ``p (1 − cos α)`` less ground, the loop needs that much more."""
    def excess(pins: np.ndarray) -> float:
        d = np.diff(pins, axis=0)
        return float(np.linalg.norm(d, axis=1).sum() - np.abs(d[:, 0]).sum())

    design = np.column_stack([s["chain"]["x"], s["chain"]["z"]])
    return excess(s["pose"]["chain"]["pins"]) - excess(design)


def static_equilibrium(params: dict | None = None, iterations: int = 20) -> dict:
    """Settlement and track tension together (fixed point; tension from the settled wheels,
    each wheel's belt radius reduced by its penetration into the chain, the sprocket's and idler's
    by the pin line's sink, the path lengthened by the chain's rocking).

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
        tt = track_tension(p, wheels, p["PIN_RADIUS_WHEEL"] - s["penetration"], tension=t,
                           rocking=_rocking(s))
        if abs(tt["tension"] - t) <= 1e-9 * max(abs(t), 1.0):
            break
        t = tt["tension"]
    return {"settlement": s, "tension": tt, "free": free, "design_tension": design}
