"""Hard-case runner shared by tests/hard and benchmarks/hard: build a scene document, run it and
classify the outcome as ``correct`` (error within tolerance), ``diagnosed`` (the run stopped with a
message naming the cause, or a one-line user error), ``wrong`` (finished with a wrong answer) or
``nan`` (non-finite values recorded: never acceptable)."""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tomllib

ROOT = Path(__file__).resolve().parents[2]
#: Words a failure message must contain to count as a diagnosis that names its cause.
CAUSES = ("Newton", "singular", "non-finite", "line search", "stability", "step", "locking")


@dataclass(frozen=True)
class Outcome:
    """Classified result of one hard case (``error`` relative, NaN when not computed)."""

    status: str
    error: float
    time: float
    message: str


def base_doc(name: str = "cantilever_small") -> dict:
    """A verification scene's TOML document."""
    path = ROOT / "samples" / "verification" / f"{name}.toml"
    if not path.exists():
        path = ROOT / "samples" / "sweeps" / f"{name}.toml"
    return tomllib.loads(path.read_text(encoding="utf-8"))


def thin_cantilever(
    slenderness: float,
    model: str,
    k: float = 1.0,
    n: int = 8,
    nu: float = 0.0,
    remedy: str = "none",
    width: float = 0.1,
    load_steps: int = 5,
) -> tuple[dict, np.ndarray]:
    """Cantilever L = 2 m of height L/slenderness under a tip force P = k EI/L² (statics), and the
    reference tip displacement: the extensible elastica of the cable law (shear and Poisson effects
    of a slender beam are below 1e-5 of it for slenderness ≥ 1e3). ``model`` is a force-model
    line of ``icada bench`` (``"cable-eb"``, ``"continuum rule=422"``, ...: model, rule, element)."""
    from icada.bench import elastica
    from icada.bench.ladders import FORCE_LINES

    d = copy.deepcopy(base_doc())
    L, E = 2.0, 2.07e11
    h = L / slenderness
    A, I = width * h, width * h**3 / 12.0
    P = k * E * I / L**2
    d["section"] = {"width": width, "height": h}
    d["loads"]["tip"]["value"] = [0.0, -P]
    line = dict(FORCE_LINES[model])
    d["force"] = {
        "model": line["force.model"],
        **({"rule": line["force.rule"]} if "force.rule" in line else {}),
        # explicit: the scene default is the remedy whenever ν ≠ 0
        **({"poisson_remedy": remedy} if line["force.model"] == "continuum" else {}),
    }
    d["element"] = {"type": line["element.type"]}
    d["material"]["nu"] = nu
    d["geometry"]["n_elements"] = n
    d["integrator"]["load_steps"] = load_steps
    return d, elastica(L, E * A, E * I, [0.0, -P])


def run_doc(
    doc: dict,
    probe: str,
    reference,
    tol: float,
    final_only: bool = True,
    scale: float | None = None,
) -> Outcome:
    """Run ``doc`` and classify it against ``reference`` (probe values, last row if final_only)."""
    from icada.errors import IcadaError
    from icada.scenes import parse_scene
    from icada.scenes.builder import build, run
    from solver.errors import SolverError

    t0 = time.perf_counter()
    try:
        res = run(build(parse_scene(doc, "hard-case.toml")))
    except (IcadaError, SolverError) as exc:
        msg = str(exc)
        return Outcome(
            "diagnosed" if "\n" not in msg else "wrong", np.nan, time.perf_counter() - t0, msg
        )
    dt = time.perf_counter() - t0
    values = res.probes[probe]
    if not np.all(np.isfinite(values)) or not np.all(np.isfinite(res.q)):
        return Outcome("nan", np.nan, dt, res.message)
    if not res.success:
        named = any(c in res.message for c in CAUSES)
        return Outcome("diagnosed" if named else "wrong", np.nan, dt, res.message)
    ref = np.asarray(reference, dtype=float)
    got = values[-1] if final_only else values
    s = float(np.max(np.abs(ref))) if scale is None else scale
    err = float(np.max(np.abs(got - ref)) / s)
    return Outcome("correct" if err <= tol else "wrong", err, dt, res.message)
