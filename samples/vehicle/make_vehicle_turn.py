"""The full thesis vehicle in 3-D with spatial rigid bodies, toward cornering (issue 12).

``python samples/vehicle/make_vehicle_turn.py [OUTDIR]`` writes ``full_vehicle_turn.toml``:
``full_vehicle_3d.toml`` (make_vehicle_3d, the same tracks, contacts, springs and numbers) with
every rigid body a spatial one (``type = "spatial"``, natural coordinates; Table I's roll, yaw and
pitch inertias of the chassis, the wheels' spin and transverse moments), each side's bodies in
its track's plane ``z = ∓1.0795 m``, and

* the revolute joints (sprocket–chassis, arm–chassis, wheel–arm, idler–carrier) spatial
  revolute joints about the wheels' axis z, the points in 3-D;
* the tensioner's slide a spatial prismatic joint along x;
* the suspension springs and the tensioners spring-dampers between spatial bodies;
* the wheels spatial wheels of the belt and sprocket contacts (solver.contact.wheels), of the
  shoe's width.

The sprockets' drive: a spatial body's rotation is not a driven coordinate (drivers prescribe a
spatial body's centre only), so each sprocket turns on its revolute joint under an
``axle_drive`` (solver.spatial_forces.AxleDrive): the torque ``c (ω_ref(t) − ω_rel)`` holds its
rate relative to the chassis to make_vehicle's ramp times ``SPEED`` (skid steer: the left
track at 0.7 × the right) within ``τ / c``. The tracks' meshes are make_vehicle_3d's
``track_*_links.h5``.

``--element beam3d`` (``main(outdir, "beam3d")``) turns ``full_vehicle_3d_beam.toml`` spatial by
the same code: ``full_vehicle_turn_beam.toml``, the tracks fully parameterised beam3d links closed
by spatial pins (Eq. 3.10: the shoe's out-of-plane bending and torsion), their belts on the
links' inner face; its meshes are make_vehicle_3d's ``track_*_beam_links.h5``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import tomllib

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import make_vehicle as mv  # noqa: E402
import make_vehicle_3d as mv3  # noqa: E402

__all__ = ["C_DRIVE", "INERTIA", "SCENES", "SPEED", "main", "scene_doc", "scene_text"]

#: principal moments along the world axes x (forward), y (up), z (lateral: the wheels' spin
#: axis) [kg m²], Table I (docs: /work/shared/reference/tracked-vehicle.md §1.1); the carrier's
#: chosen (make_vehicle.CARRIER)
INERTIA = {
    "chassis": (1786.92, 10449.67, 10721.22),  # roll, yaw, pitch
    "sprocket": (12.22, 12.22, 13.87),
    "idler": (12.55, 12.55, 14.70),
    "wheel": (19.82, 19.82, 26.06),
    "arm": (0.37, 0.77, 0.77),
    "carrier": (0.01, 0.01, 0.01),
}

#: the sprockets' speeds, times make_vehicle's drive: skid steer, the left track slower
SPEED = {"_l": 0.7, "_r": 1.0}
#: the axle drives' speed control [N m s/rad]: a sprocket torque of 10 kN m lags 0.01 rad/s
C_DRIVE = 1.0e6

#: the scene written for each track element (make_vehicle_3d.VARIANTS: the straight scene read)
SCENES = {"cable3d": "full_vehicle_turn", "beam3d": "full_vehicle_turn_beam"}

HEAD = """# The full vehicle of the thesis APC (Hamed 2014 §4.7) in 3-D with spatial rigid bodies
# (roll and yaw free): {source}.toml's tracks, contacts and springs, every body spatial
# in its track's plane, spatial revolute joints about z, the tensioners spatial prismatic
# joints, the sprockets speed-controlled axles (skid steer: left 0.7 x right). Written by
# samples/vehicle/make_vehicle_turn.py{option}; docs/vehicle.md {section}.
"""


def _z(body: str) -> float:
    """The plane of a body: its side's track (``_l``, ``_r``), the chassis's symmetry plane."""
    for side, z, _ in mv3.SIDES:
        if body.endswith(side):
            return z
    return 0.0


def _kind(body: str) -> str:
    return next(k for k in INERTIA if body.startswith(k))


def _marker(m, bodies: dict, z_joint: float):
    """A planar marker in 3-D: a body point gets the z of ``z_joint`` in that body's frame."""
    if isinstance(m, str):
        return m if _z(m) == z_joint else {"body": m, "point": [0.0, 0.0, z_joint - _z(m)]}
    return {"body": m["body"], "point": [*m.get("point", (0.0, 0.0)), z_joint - _z(m["body"])]}


def _plane(*names: str) -> float:
    """The plane of a joint or force between bodies: the side's (the chassis has none)."""
    zs = [_z(n if isinstance(n, str) else n["body"]) for n in names]
    return next((z for z in zs if z != 0.0), 0.0)


def scene_doc(element: str = "cable3d", folder: Path = HERE) -> dict:
    """The straight scene of the ``element`` variant (make_vehicle_3d's, a beam3d's belt
    surfaces read from its links in ``folder``), its tables turned spatial (see the module
    docstring)."""
    doc = tomllib.loads(mv3.scene_text(element, folder))
    doc["scene"] = {"name": SCENES[element],
                    "description": "thesis APC in 3-D, spatial bodies: settle, then skid steer"}
    bodies = doc["bodies"]
    for name, b in bodies.items():
        b["type"] = "spatial"
        b["inertia"] = list(INERTIA[_kind(name)])
        b["position"] = [*b["position"], _z(name)]
        if "radius" in b:
            b["width"] = mv.WIDTH
    for j in doc["joints"].values():
        z = _plane(j["first"], j["second"])
        j["first"], j["second"] = (_marker(j[k], bodies, z) for k in ("first", "second"))
        if j["type"] != "fixed":
            j["axis"] = [1.0, 0.0, 0.0] if j["type"] == "prismatic" else [0.0, 0.0, 1.0]
    for f in doc["forces"].values():
        z = _plane(f["first"], f["second"])
        f["first"], f["second"] = (_marker(f[k], bodies, z) for k in ("first", "second"))
    t0, t1 = mv.DRIVE_TIMES
    for name, d in doc.pop("drivers").items():  # the sprocket drives: speed-controlled axles
        side = name.removesuffix("_drive")[-2:]
        doc["forces"][name] = {
            "type": "axle_drive", "first": "chassis", "body": d["body"], "damping": [C_DRIVE],
            "value": [mv.DRIVE_OMEGA * SPEED[side]],
            "function": {"type": "ramp", "times": [t0, t1], "values": [0.0, 1.0]}}
        doc["probes"][f"{d['body']}_motion"] = {"quantity": "body", "body": d["body"]}
    probes = doc["probes"]
    probes.pop("chassis_height")  # a spatial body's probe is all its coordinates
    return doc


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return repr(float(v)) if isinstance(v, float) else repr(v)


def _tables(doc: dict, prefix: str = "") -> str:
    """TOML of nested tables (values: numbers, strings, booleans, lists, inline tables)."""
    plain = {k: v for k, v in doc.items() if not isinstance(v, dict) or prefix and _inline(v)}
    nested = {k: v for k, v in doc.items() if k not in plain}
    s = ""
    if plain:
        s += f"\n[{prefix[:-1]}]\n" if prefix else ""
        s += "".join(f"{k} = {_value(v)}\n" for k, v in plain.items())
    for k, v in nested.items():
        s += _tables(v, f"{prefix}{k}.")
    return s


def _inline(v: dict) -> bool:
    """Whether a table is written inline: a marker or a time function (no nested tables)."""
    return not any(isinstance(x, dict) for x in v.values()) and (
        {"body", "ground"} & set(v) or "type" in v and "times" in v)


def scene_text(element: str = "cable3d", folder: Path = HERE) -> str:
    """The whole ``full_vehicle_turn.toml`` (``full_vehicle_turn_beam.toml`` for beam3d)."""
    beam = element == "beam3d"
    head = HEAD.format(source=mv3.VARIANTS[element].scene, option=" --element beam3d" * beam,
                       section="§9.8" if beam else "§9.6")
    return head + _tables(scene_doc(element, folder))


def main(outdir: Path = HERE, element: str = "cable3d") -> None:
    """Write the ``element`` variant's cornering scene to ``outdir`` (its meshes there)."""
    outdir.mkdir(parents=True, exist_ok=True)
    for side, _, _ in mv3.SIDES:  # the tracks' meshes: make_vehicle_3d's
        mesh = f"track_{mv3.NAMES[side]}{mv3.VARIANTS[element].links}"
        if not (outdir / mesh).exists():
            option = " --element beam3d" * (element == "beam3d")
            raise SystemExit(f"{outdir / mesh} missing: run make_vehicle_3d.py {outdir}{option} "
                             "first")
    name = f"{SCENES[element]}.toml"
    (outdir / name).write_text(scene_text(element, outdir))
    print(f"{name} written to {outdir}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description="the cornering vehicle scene (docs/vehicle.md §9.6)")
    ap.add_argument("outdir", nargs="?", type=Path, default=HERE)
    ap.add_argument("--element", choices=tuple(SCENES), default="cable3d",
                    help="the track links: cable3d + eb_pin (default) or beam3d + spatial_pin")
    args = ap.parse_args()
    main(args.outdir, args.element)
