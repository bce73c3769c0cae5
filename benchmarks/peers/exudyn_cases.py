"""The peer problems set up in Exudyn (planar ANCF cable ``ObjectANCFCable2D``), same parameters as
the icada scenes. Exudyn is installed only for these benchmarks (``pip install exudyn``; the
``peers`` extra of pyproject); nothing in icada or solver imports it.

Each function returns ``(result, wall_seconds)`` where the wall time covers the solve only (model
assembly is reported by neither side).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import solve_seconds, timed  # noqa: E402


def _quiet():
    """Exudyn prints solver progress from C++ to fd 1; keep the benchmark table readable."""
    import warnings

    import exudyn as exu

    exu.config.printToConsole = bool(os.environ.get("EXU_VERBOSE"))
    # The straight-line generator and writeSolutionToFile are deprecated, not broken, in 1.13.
    warnings.filterwarnings("ignore", category=DeprecationWarning, module=__name__)
    return exu


def _cable(exu, mbs, L, n, EA, EI, rhoA, fixed0, gravity=(0.0, 0.0, 0.0)):
    from exudyn.beams import GenerateStraightLineANCFCable2D
    from exudyn.utilities import Cable2D

    tmpl = Cable2D(physicsMassPerLength=rhoA, physicsBendingStiffness=EI, physicsAxialStiffness=EA)
    return GenerateStraightLineANCFCable2D(
        mbs,
        [0, 0, 0],
        [L, 0, 0],
        n,
        tmpl,
        massProportionalLoad=list(gravity),
        fixedConstraintsNode0=fixed0,
    )


def cantilever(n: int, load_steps: int, L=2.0, E=2.07e11, b=0.1, h=0.1, k=5.0, rho=7850.0):
    """Clamped cable (position and r'_y fixed at the root, Exudyn's clamp), dead tip force
    P = k EI/L² along −y, static solver with ``load_steps`` increments. Returns the tip
    displacement (2,) in m and the wall time of ``SolveStatic``."""
    exu = _quiet()
    from exudyn.utilities import Force, MarkerNodePosition

    A, I = b * h, b * h**3 / 12
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nodes = _cable(exu, mbs, L, n, E * A, E * I, rho * A, [1, 1, 0, 1])[0]
    m = mbs.AddMarker(MarkerNodePosition(nodeNumber=nodes[-1]))
    mbs.AddLoad(Force(markerNumber=m, loadVector=[0, -k * E * I / L**2, 0]))
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.staticSolver.numberOfLoadSteps = load_steps
    ss.staticSolver.newton.relativeTolerance = 1e-10
    ss.solutionSettings.writeSolutionToFile = False
    wall = solve_seconds(timed(lambda: exu.SolveStatic(mbs, ss)))
    u = mbs.GetNodeOutput(nodes[-1], exu.OutputVariableType.Displacement)
    return np.array(u[:2]), wall


def pendulum(
    n: int, step: float, t_end=0.05, L=1.0, E=2.0e9, b=0.02, h=0.02, rho=7850.0, rho_inf=0.9
):
    """Pinned cable released horizontally under gravity (9.81 m/s² along −y), generalized-α with
    spectral radius ``rho_inf`` (icada's pendulum scene uses HHT α = −0.05, ρ∞ ≈ 0.905). Returns
    the tip position (2,) at ``t_end`` and the wall time of ``SolveDynamic``."""
    exu = _quiet()

    A, I = b * h, b * h**3 / 12
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nodes = _cable(exu, mbs, L, n, E * A, E * I, rho * A, [1, 1, 0, 0], (0.0, -9.81, 0.0))[0]
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.timeIntegration.endTime = t_end
    ss.timeIntegration.numberOfSteps = int(round(t_end / step))
    ss.timeIntegration.generalizedAlpha.spectralRadius = rho_inf
    ss.timeIntegration.newton.relativeTolerance = 1e-10
    ss.solutionSettings.writeSolutionToFile = False
    ss.timeIntegration.verboseMode = 0
    wall = solve_seconds(timed(lambda: exu.SolveDynamic(mbs, ss)))
    r = mbs.GetNodeOutput(nodes[-1], exu.OutputVariableType.Position)
    return np.array(r[:2]), wall


def chain(
    step: float,
    t_end: float = 1.0,
    E: float = 2e11,
    per_link: int = 1,
    n_links: int = 8,
    L: float = 1.0,
    b: float = 0.01,
    h: float = 0.01,
    rho: float = 7200.0,
    rho_inf: float = 0.8,
    sample_dt: float = 0.25,
):
    """Thesis §2.6.1 eight-link chain: ``n_links`` cables of ``per_link`` ``ObjectANCFCable2D``
    elements each (own nodes per link, so the slopes jump at the pins), consecutive links tied by
    ``ObjectJointRevolute2D`` between end-node positions, the first node driven as
    ``(X(t), 0)`` with ``X = −0.01 sin(0.1 π t)`` m (``CoordinateConstraint`` with a Python
    offset user function), gravity 9.81 m/s² along −y, every node starting with ``dX/dt(0)``.
    Generalized-α with spectral radius ``rho_inf``. Returns the last link's tip position at
    ``t = sample_dt, 2 sample_dt, …, t_end``, shape (k, 2) in m, and the wall time of
    ``SolveDynamic``."""
    exu = _quiet()
    from exudyn.utilities import (
        Cable2D,
        CoordinateConstraint,
        LoadMassProportional,
        MarkerBodyMass,
        MarkerNodeCoordinate,
        MarkerNodePosition,
        NodePoint2DSlope1,
        NodePointGround,
        RevoluteJoint2D,
        SensorNode,
    )

    A, I = b * h, b * h**3 / 12
    w = 0.1 * np.pi
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.AddNode(NodePointGround())
    le = L / (n_links * per_link)
    first = prev_end = None
    for k in range(n_links):  # model assembly, not timed
        x0 = k * L / n_links
        nodes = [
            mbs.AddNode(
                NodePoint2DSlope1(
                    referenceCoordinates=[x0 + j * le, 0, 1, 0],
                    initialVelocities=[-0.01 * w, 0, 0, 0],
                )
            )
            for j in range(per_link + 1)
        ]
        for j in range(per_link):
            o = mbs.AddObject(
                Cable2D(
                    nodeNumbers=[nodes[j], nodes[j + 1]],
                    length=le,
                    massPerLength=rho * A,
                    bendingStiffness=E * I,
                    axialStiffness=E * A,
                )
            )
            mm = mbs.AddMarker(MarkerBodyMass(bodyNumber=o))
            mbs.AddLoad(LoadMassProportional(markerNumber=mm, loadVector=[0, -9.81, 0]))
        if k == 0:
            first = nodes[0]
        else:
            ma = mbs.AddMarker(MarkerNodePosition(nodeNumber=prev_end))
            mb = mbs.AddMarker(MarkerNodePosition(nodeNumber=nodes[0]))
            mbs.AddObject(RevoluteJoint2D(markerNumbers=[ma, mb]))
        prev_end = nodes[-1]
    mg = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    mx = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=first, coordinate=0))
    my = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=first, coordinate=1))

    def base(mbs, t, item, offset):
        # CoordinateConstraint: q(marker 1) - q(marker 0) = offset
        return -0.01 * np.sin(w * t)

    mbs.AddObject(CoordinateConstraint(markerNumbers=[mg, mx], offsetUserFunction=base))
    mbs.AddObject(CoordinateConstraint(markerNumbers=[mg, my]))
    sens = mbs.AddSensor(
        SensorNode(
            nodeNumber=prev_end,
            storeInternal=True,
            outputVariableType=exu.OutputVariableType.Position,
        )
    )
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.timeIntegration.endTime = t_end
    ss.timeIntegration.numberOfSteps = int(round(t_end / step))
    ss.timeIntegration.generalizedAlpha.spectralRadius = rho_inf
    # 1e-10 sits at the round-off floor of this stiff (EA = 2e7 N) system: Newton then stalls
    ss.timeIntegration.newton.relativeTolerance = 1e-8
    ss.timeIntegration.verboseMode = int(os.environ.get("EXU_VERBOSE", 0))
    ss.solutionSettings.writeSolutionToFile = False
    ss.solutionSettings.sensorsWritePeriod = step
    wall = solve_seconds(timed(lambda: exu.SolveDynamic(mbs, ss)))
    data = np.asarray(mbs.GetSensorStoredData(sens))  # columns t, x, y, z
    ts = sample_dt * np.arange(1, int(round(t_end / sample_dt)) + 1)
    idx = np.searchsorted(data[:, 0], ts - 0.5 * step)
    return data[idx, 1:3], wall


def belt_drive(
    n: int, step: float, n_seg: int = 4, par: dict | None = None, segment_normals: bool = False
):
    """Two-pulley planar belt drive (``belt_drive.BELT``, same parameters and geometry as
    ``belt_drive.icada_belt``): a closed belt of ``n`` ``ObjectANCFCable2D`` elements (node
    ``n − 1`` joined to node 0; strains relative to the curved reference, which is the
    stress-free stadium of span ``d0``; started stretched on the stadium of span ``d``), two
    ``NodeRigidBody2D`` pulleys held at their centres by ``CoordinateConstraint`` s — the
    driving one's angle prescribed (offset user function = ∫ω ramp), the driven one with
    inertia ``J`` and a resisting ``Torque`` ramp (load user function) — and one
    ``ObjectContactFrictionCircleCable2D`` per element and pulley with ``n_seg`` contact
    segments. The pressure law of ``BELT`` (per unit area) becomes per-segment constants
    ``k w L_seg``, ``c_d w L_seg`` and the friction velocity penalty ``c_t w L_seg``
    (no tangential stiffness). Generalized-α with ``rho_inf``, ``step`` [s].

    Returns ``(dict, wall)``: ``t`` (k,) = ``belt_drive.SAMPLE_T`` up to ``t_end``, ``omega2``
    (k,) [rad/s], ``tensions`` (k, 2) [N] upper/lower span (``belt_drive.span_tensions``,
    stretch law), ``success``; and the wall time of ``SolveDynamic`` [s]."""
    exu = _quiet()
    from belt_drive import BELT, SAMPLE_T, belt_geometry, span_tensions
    from exudyn.utilities import (
        Cable2D,
        CoordinateConstraint,
        MarkerBodyCable2DShape,
        MarkerNodeCoordinate,
        MarkerNodeRigid,
        NodeGenericData,
        NodePoint2DSlope1,
        NodePointGround,
        NodeRigidBody2D,
        ObjectContactFrictionCircleCable2D,
        RigidBody2D,
        SensorNode,
        Torque,
    )

    par = BELT if par is None else par
    g = belt_geometry(n, par)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ref, init = g["ref"].reshape(n, 4), g["init"].reshape(n, 4)
    nodes = [  # model assembly, not timed
        mbs.AddNode(
            NodePoint2DSlope1(
                referenceCoordinates=list(ref[k]), initialCoordinates=list(init[k] - ref[k])
            )
        )
        for k in range(n)
    ]
    cables = [
        mbs.AddObject(
            Cable2D(
                nodeNumbers=[nodes[k], nodes[(k + 1) % n]],
                length=float(g["length"][k]),
                massPerLength=par["rhoA"],
                bendingStiffness=par["EI"],
                axialStiffness=par["EA"],
                axialDamping=par["axial_damping"],
                strainIsRelativeToReference=1.0,
            )
        )
        for k in range(n)
    ]
    ground = mbs.AddNode(NodePointGround())
    mg = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    t0, t1, w1, M = par["t0"], par["t1"], par["omega"], par["torque"]

    def ramp(t):  # 0 before t0, linear to 1 at t1, then 1
        return min(max((t - t0) / (t1 - t0), 0.0), 1.0)

    def angle(mbs, t, item, offset):  # ∫ω: CoordinateConstraint q(marker 1) − q(marker 0) = offset
        s = min(max(t, t0), t1) - t0
        return w1 * (0.5 * s * s / (t1 - t0) + max(t - t1, 0.0))

    def resist(mbs, t, vec):  # Torque user function (mbs, t, loadVector)
        return [0.0, 0.0, -M * ramp(t)]

    pulleys = []
    for cx, J in ((0.0, par["J_driving"]), (par["d"], par["J_driven"])):
        nd = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[cx, 0.0, 0.0]))
        mbs.AddObject(RigidBody2D(physicsMass=1.0, physicsInertia=J, nodeNumber=nd))
        for c in (0, 1):  # centre fixed
            mc = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nd, coordinate=c))
            mbs.AddObject(CoordinateConstraint(markerNumbers=[mg, mc]))
        pulleys.append((nd, mbs.AddMarker(MarkerNodeRigid(nodeNumber=nd))))
    m_angle = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=pulleys[0][0], coordinate=2))
    mbs.AddObject(CoordinateConstraint(markerNumbers=[mg, m_angle], offsetUserFunction=angle))
    mbs.AddLoad(
        Torque(markerNumber=pulleys[1][1], loadVector=[0.0, 0.0, -M], loadVectorUserFunction=resist)
    )
    scale = par["width"] * float(g["length"][0]) / n_seg  # pressure law -> per segment
    for k in range(n):
        for _, mp in pulleys:
            mc = mbs.AddMarker(
                MarkerBodyCable2DShape(
                    bodyNumber=cables[k], numberOfSegments=n_seg, verticalOffset=0.0
                )
            )
            data = mbs.AddNode(
                NodeGenericData(
                    initialCoordinates=[0.1] * n_seg + [-2] * n_seg + [0.0] * n_seg,
                    numberOfDataCoordinates=3 * n_seg,
                )
            )
            mbs.AddObject(
                ObjectContactFrictionCircleCable2D(
                    markerNumbers=[mp, mc],
                    nodeNumber=data,
                    numberOfContactSegments=n_seg,
                    contactStiffness=par["k"] * scale,
                    contactDamping=par["c_d"] * scale,
                    frictionVelocityPenalty=par["c_t"] * scale,
                    frictionStiffness=0.0,
                    frictionCoefficient=par["mu"],
                    circleRadius=par["R"],
                    useSegmentNormals=segment_normals,
                )
            )
    s_om = mbs.AddSensor(
        SensorNode(
            nodeNumber=pulleys[1][0],
            storeInternal=True,
            outputVariableType=exu.OutputVariableType.AngularVelocity,
        )
    )
    s_nodes = [
        mbs.AddSensor(
            SensorNode(
                nodeNumber=nd,
                storeInternal=True,
                outputVariableType=exu.OutputVariableType.Coordinates,
            )
        )
        for nd in nodes
    ]
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.timeIntegration.endTime = par["t_end"]
    ss.timeIntegration.numberOfSteps = int(round(par["t_end"] / step))
    ss.timeIntegration.generalizedAlpha.spectralRadius = par["rho_inf"]
    ss.timeIntegration.newton.relativeTolerance = 1e-8
    ss.timeIntegration.verboseMode = int(os.environ.get("EXU_VERBOSE", 0))
    ss.solutionSettings.writeSolutionToFile = False
    ss.solutionSettings.sensorsWritePeriod = step
    # A step whose stick/slip/contact states do not settle in the discontinuous iteration is
    # rejected and retried with a smaller step (adaptive, the default). Exudyn's default,
    # ignoreMaxIterations = True, accepts it instead: the stale friction states then make the
    # driven pulley oscillate by ±50 % (ω2 even reverses at h = 2 ms) and slow Newton 4–20×.
    ss.timeIntegration.discontinuous.ignoreMaxIterations = False
    def solve() -> bool:
        try:
            exu.SolveDynamic(mbs, ss)
        except Exception:  # Exudyn raises on a failed solve; report it as a failed run
            return False
        return True

    run = timed(solve)
    ok, wall = run.value, solve_seconds(run)
    ts = SAMPLE_T[SAMPLE_T <= par["t_end"] + 1e-12]
    k = len(ts)
    out = {
        "t": ts,
        "omega2": np.full(k, np.nan),
        "tensions": np.full((k, 2), np.nan),
        "success": ok,
    }
    om = np.asarray(mbs.GetSensorStoredData(s_om))  # columns t, ω_z
    if not ok or om.shape[0] == 0 or om[-1, 0] < par["t_end"] - 0.5 * step:
        out["success"] = False
        return out, wall
    idx = np.searchsorted(om[:, 0], ts - 0.5 * step)
    out["omega2"] = om[idx, -1]
    coords = np.stack([np.asarray(mbs.GetSensorStoredData(s))[idx, 1:5] for s in s_nodes], 1)
    cur = (coords + ref[None]).reshape(k, n, 2, 2)  # displacements + reference
    out["tensions"] = np.array([span_tensions(c, par, "stretch") for c in cur])
    return out, wall


if __name__ == "__main__":  # smoke run
    print(
        cantilever(16, 10),
        pendulum(4, 1e-3),
        file=sys.stderr if os.environ.get("Q") else sys.stdout,
    )
