"""All numerical tolerances of the solver, in one place (icada's are in ``icada/tolerances.py``).

Relative tolerances are dimensionless and say what they are relative to. Physical constants and
algorithm parameters (line-search constants, contraction rates, step factors) are not tolerances
and stay with their algorithm. Not yet here: the tolerances of contact, bodies, joints, the
multibody system and the force kernels (solver/contact.py, bodies.py, joints.py, multibody.py,
system.py, forces/), which are being rewritten.
"""

from __future__ import annotations

__all__ = [
    "AXIS_COS_TOL",
    "BAND_CHECK_TOL",
    "BAND_DROP_TOL",
    "BAND_RESIDUAL_TOL",
    "CONSISTENCY_TOL",
    "ENERGY_TOL",
    "FRAME_SINGULAR_TOL",
    "INITIAL_CONSTRAINT_TOL",
    "IVP_ATOL",
    "IVP_RTOL",
    "LANDING_TOL",
    "LOCKING_TOL",
    "LSQR_TOL",
    "MIN_STEP_SLACK",
    "NEWTON_TOL",
    "PARALLEL_TOL",
    "PRUNE_TOL",
    "PROJECTION_TOL",
    "RANGE_SLACK",
    "RANK_TOL",
    "REFERENCE_TOL",
    "ROUNDOFF_TOL",
    "ROUNDOFF_ULPS",
    "STAGNATION_TOL",
    "STATIC_NEWTON_TOL",
    "STEP_MATCH_TOL",
    "STRAIGHT_TOL",
    "ZERO_COEFF_TOL",
]

# ------------------------------------------------------------------------------ geometry
#: Two directions are parallel when the part of one normal to the other is below this share of
#: its length (a frame cannot be built from a tangent and an up-vector along it).
PARALLEL_TOL = 1e-12
#: A spatial cable's reference is straight where its curvature times the element size is below
#: this (rad): |r_x × r_xx| of a straight link from CAD is round-off (1e-17 … 1e-16 rad), and a
#: κ0 > 0 makes the density's κ0/κ³ term singular at the straight state.
STRAIGHT_TOL = 1e-12
#: A marker frame ``[f₁ f₂ f₃]`` is singular when ``|det| / (|f₁| |f₂| |f₃|)`` is below this (a
#: spatial joint cannot express its axis in it).
FRAME_SINGULAR_TOL = 1e-9
#: A pin axis is along a cable when ``1 − |cos θ|`` is below this (θ ≲ 4.5e-5 rad): a cable has
#: no section gradients, so it can only turn about its own axis.
AXIS_COS_TOL = 1e-9

# --------------------------------------------------------- linear constraints e = B q + b
#: A joint equation whose residual after eliminating the earlier joints is below this share of
#: its own size depends on them (the rank test of the elimination).
RANK_TOL = 1e-10
#: A dependent joint equation whose right-hand side differs from the earlier joints' by less than
#: this share of ``max(1, |rhs|)`` is redundant; more is an inconsistent joint set.
CONSISTENCY_TOL = 1e-9
#: The reference configuration must satisfy every joint to this share of ``max(1, |x0|)`` (a
#: larger residual is a joint that does not fit the geometry it was built for).
REFERENCE_TOL = 1e-9
#: A coefficient of B below this share of its row's largest is rounding noise and dropped
#: (about ε/2: what is left of a cancelled sum).
PRUNE_TOL = 1e-16
#: Coefficients of B below this (absolute; B is dimensionless) are exact zeros left by cancellation.
ZERO_COEFF_TOL = 1e-15
#: The windowed banded solve of a C2 run accepts a window whose residual outside it is below this
#: share of ``|B| · |y|`` (round-off level) ...
BAND_RESIDUAL_TOL = 1e-16
#: ... drops solution entries below this share of the largest (they underflow any use) ...
BAND_DROP_TOL = 1e-18
#: ... and is checked against the joint equations to this share (above it: the general path).
BAND_CHECK_TOL = 1e-12

# ------------------------------------------------------------------------------- Newton
#: Default relative force-residual tolerance of HHT / generalized-α Newton iterations.
NEWTON_TOL = 1e-8
#: Default relative residual tolerance of static load stepping (statics has no inertia scale,
#: so it is tighter than :data:`NEWTON_TOL`).
STATIC_NEWTON_TOL = 1e-10
#: A Newton update below this many units of round-off (relative to ‖q‖∞) means converged.
ROUNDOFF_ULPS = 64.0
#: Relative residual below which a Newton iteration that stopped contracting on a fresh matrix
#: is at the round-off floor of the assembled forces and is accepted (HHT ``roundoff_tol``).
ROUNDOFF_TOL = 1e-5
#: Default relative energy-norm tolerance of a static Newton correction, ``|Δqᵀ R| / W0``.
ENERGY_TOL = 1.0e-16
#: A static correction energy below this share of W0 that no longer halves is the round-off floor.
STAGNATION_TOL = 1.0e-10
#: Default share of the strain energy in transverse section strains that diagnoses locking.
LOCKING_TOL = 1.0e-2
#: Initial states must satisfy the constraints (position and velocity level) to this share of
#: ``|Φ_q| · |q|`` (resp. ``|Φ_q| · max(|v|, 1)``): the index-3 methods do not project them.
INITIAL_CONSTRAINT_TOL = 1e-8
#: The explicit methods project positions back onto ``Φ = 0`` until ``‖Φ‖∞`` is below this share
#: of ``max(1, ‖q‖∞)`` (a few hundred ulps of the coordinates: Newton converges quadratically
#: to the round-off of Φ).
PROJECTION_TOL = 1e-13
#: Tolerance of the least-squares multipliers of a static start (``scipy.sparse.linalg.lsqr``
#: ``atol``/``btol``).
LSQR_TOL = 1e-14

# --------------------------------------------------------------------------- time steps
#: A step within this share of the time left lands on the output time (no round-off sliver).
LANDING_TOL = 1e-9
#: Two step sizes within this share of each other are the same step (the factorisation is kept).
STEP_MATCH_TOL = 1e-9
#: Halving stops once the half step is below the minimum step by more than this share.
MIN_STEP_SLACK = 1e-12
#: A parameter at a bound of its range computed in floating point (e.g. HHT α = −1/3) is in range
#: within this (absolute; the parameters are dimensionless and of order one).
RANGE_SLACK = 1e-15
#: Default relative / absolute tolerance of the scipy (solve_ivp, LSODA/VODE) adapters.
IVP_RTOL = 1e-6
IVP_ATOL = 1e-9
