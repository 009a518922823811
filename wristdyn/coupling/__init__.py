"""Cross-coupling of a tendon-driven wrist: inertial, transmission and closed-loop.

Thesis 5.5 defines cross-coupling as the rotation of one joint caused by the rotation of
another, in degrees per degree (or %), and names two causes: backlash from tendon slack
(a major concern) and inertia (ignored below 10 rpm). This package measures each:

* :mod:`~wristdyn.coupling.inertial` — from Pinocchio's M(q) and C(q, q̇) q̇ over the
  workspace: normalised mass coupling, induced accelerations (joint free / held),
  velocity-product torques against friction and motor torque;
* :mod:`~wristdyn.coupling.transmission` — from the coupling matrix R and the tendon
  laws: locked-motor and servoed static coupling, slack free play and the hysteresis
  loops it draws, loads (gravity, payload);
* :mod:`~wristdyn.coupling.servo` — in closed-loop simulation of the exact plant under
  the rig's controllers, step and sinusoid on one axis, the others held at zero;
* :mod:`~wristdyn.coupling.report` — the per-pair deg/deg table and the verdict on the
  thesis's claim.

Convention everywhere: a coupling matrix C has rows = the responding joint j and
columns = the moved joint i, C[j, i] in rad/rad (= deg/deg), C[i, i] = 1; the pair
"i → j" names C[j, i].
"""

from wristdyn.coupling.inertial import (
    InertialMaps,
    JointTorqueBudget,
    centrifugal_matrix,
    drive_inertia,
    drive_limited_acceleration,
    free_acceleration_coupling,
    held_reaction,
    inertial_maps,
    mass_matrix,
    normalized_coupling,
    speed_for_torque,
    speed_sets,
    torque_budget,
    velocity_torques,
    worst_velocity_torque,
)
from wristdyn.coupling.report import (
    AnalysisSettings,
    ClosedLoopResult,
    InertialResult,
    ShareCheck,
    TransmissionResult,
    Verdict,
    analyse_closed_loop,
    analyse_inertial,
    analyse_transmission,
    held_coupling,
    inertial_verdict,
    markdown_pair_table,
    pair_table,
    perturbation_spreads,
    summary_columns,
)
from wristdyn.coupling.servo import (
    CONTROLLERS,
    ClosedLoopRun,
    Experiment,
    LinkDynamicsPlant,
    coupling_matrix_from_runs,
    independent_drive,
    simulate_experiments,
)
from wristdyn.coupling.transmission import (
    HysteresisLoop,
    cable_equilibrium,
    free_play,
    gravity_load,
    hysteresis_loop,
    load_coupling,
    locked_motor_coupling,
    lost_length_laws,
    servoed_coupling,
    sweep_path,
    with_payload,
)
from wristdyn.coupling.workspace import WorkspaceGrid, workspace_grid

__all__ = [
    "CONTROLLERS",
    "AnalysisSettings",
    "ClosedLoopResult",
    "ClosedLoopRun",
    "Experiment",
    "HysteresisLoop",
    "InertialMaps",
    "InertialResult",
    "JointTorqueBudget",
    "LinkDynamicsPlant",
    "ShareCheck",
    "TransmissionResult",
    "Verdict",
    "WorkspaceGrid",
    "analyse_closed_loop",
    "analyse_inertial",
    "analyse_transmission",
    "cable_equilibrium",
    "centrifugal_matrix",
    "coupling_matrix_from_runs",
    "drive_inertia",
    "drive_limited_acceleration",
    "free_acceleration_coupling",
    "free_play",
    "gravity_load",
    "held_coupling",
    "held_reaction",
    "hysteresis_loop",
    "independent_drive",
    "inertial_maps",
    "inertial_verdict",
    "load_coupling",
    "locked_motor_coupling",
    "lost_length_laws",
    "markdown_pair_table",
    "mass_matrix",
    "normalized_coupling",
    "pair_table",
    "perturbation_spreads",
    "servoed_coupling",
    "simulate_experiments",
    "speed_for_torque",
    "speed_sets",
    "summary_columns",
    "sweep_path",
    "torque_budget",
    "velocity_torques",
    "with_payload",
    "workspace_grid",
    "worst_velocity_torque",
]
