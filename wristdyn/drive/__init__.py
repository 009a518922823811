"""Drive train: DC motors, gearboxes, gearmotors, catalogue data sets, per-motor spread.

* :class:`DCMotor` (:mod:`.motor`) — armature circuit, torque constant, Coulomb + viscous
  friction; L = 0 gives the quasi-static current.
* :class:`Gearbox` (:mod:`.gearbox`) — reduction and a power-flow efficiency law whose
  loss always dissipates.
* :class:`GearMotor` (:mod:`.gearmotor`) — the two behind a voltage saturation, seen from
  the output shaft; power terms that balance exactly; steady-state helpers.
* :mod:`.catalogue` — printed catalogue rows and the thesis's motors.
* :mod:`.spread` — random and calibrated motor-to-motor spread.
"""

from wristdyn.drive.catalogue import (
    FEEDBACK_MS150,
    FEEDBACK_MS150_MOTOR,
    MS150_DISC_INERTIA,
    PITTMAN_14X02_12V,
    PITTMAN_GM14602D261,
    PITTMAN_GM14602D261_75,
    PITTMAN_LOCOG_6X12,
    CatalogueRow,
    feedback_ms150_motor,
    locog_6x12_gearmotor,
)
from wristdyn.drive.gearbox import Gearbox
from wristdyn.drive.gearmotor import DriveTorques, GearMotor, PowerTerms
from wristdyn.drive.motor import DCMotor, coulomb_sign
from wristdyn.drive.spread import (
    CalibratedPair,
    calibrated_pair,
    mean_differences,
    random_spread,
    scaled_motor,
)

__all__ = [
    "FEEDBACK_MS150",
    "FEEDBACK_MS150_MOTOR",
    "MS150_DISC_INERTIA",
    "PITTMAN_14X02_12V",
    "PITTMAN_GM14602D261",
    "PITTMAN_GM14602D261_75",
    "PITTMAN_LOCOG_6X12",
    "CalibratedPair",
    "CatalogueRow",
    "DCMotor",
    "DriveTorques",
    "GearMotor",
    "Gearbox",
    "PowerTerms",
    "calibrated_pair",
    "coulomb_sign",
    "feedback_ms150_motor",
    "locog_6x12_gearmotor",
    "mean_differences",
    "random_spread",
    "scaled_motor",
]
