"""Identification of drive and rig-plant parameters from traces.

Methods (each returns an :class:`IdentificationResult`: parameters ± σ with units,
relative errors on the fitted and a validation trace, condition number, wall time):

* :func:`fit_idim` — IDIM-LS: zero-phase position filtering, central differences,
  parallel filtering and decimation, least squares (IDIM-NLS for Stribeck friction);
* :func:`fit_output_error` — output-error: simulate from the measured input, fit the
  position (and speed) by multiple shooting with IPOPT (or single shooting, LM);
* :func:`fit_closed_loop` — closed-loop output-error: simulate the known controller in the
  loop from the recorded reference, fit command and position (compiled mapaccum with exact
  sensitivities, Levenberg–Marquardt).

Models: :class:`DriveModel` (1-DOF revolute or prismatic drive with a friction variant of
:data:`FRICTION_VARIANTS`) and :class:`PlantModel` (a rig's plant ODE, joint and motor
friction free). :func:`identify` is the one-call entry point (files or traces) and
:func:`write_results` writes a result folder atomically; :mod:`.synthetic` generates
traces with known parameters.
"""

from wristdyn.identification.closed_loop import fit_closed_loop
from wristdyn.identification.controller import (
    CascadeController,
    PIDGains,
    controller_from_mapping,
    controller_from_toml,
)
from wristdyn.identification.identify import METHODS, RESULT_FILE, identify, write_results
from wristdyn.identification.idim import fit_idim
from wristdyn.identification.least_squares import levenberg_marquardt
from wristdyn.identification.loop import LoopSimulator
from wristdyn.identification.models import (
    FRICTION_VARIANTS,
    DriveModel,
    IdentificationModel,
    PlantModel,
    friction_law,
    make_model,
)
from wristdyn.identification.output_error import fit_output_error
from wristdyn.identification.result import Comparison, IdentificationResult, relative_error

__all__ = [
    "FRICTION_VARIANTS",
    "METHODS",
    "RESULT_FILE",
    "CascadeController",
    "Comparison",
    "DriveModel",
    "IdentificationModel",
    "IdentificationResult",
    "LoopSimulator",
    "PIDGains",
    "PlantModel",
    "controller_from_mapping",
    "controller_from_toml",
    "fit_closed_loop",
    "fit_idim",
    "fit_output_error",
    "friction_law",
    "identify",
    "levenberg_marquardt",
    "make_model",
    "relative_error",
    "write_results",
]
