"""Rig-1 friction values from the thesis, with the interpretation used in this package.

Thesis 4.5 gives the friction fitted in the SimMechanics model of the 1-DOF rig as
"static friction 0.003 and kinetic friction .0023", calling them coefficients of friction
without units. They were entered in the SimMechanics joint stiction actuator on the main
rotor revolute joint (thesis 4.4, fig. 4.4.5), which takes torques at the joint. They are
therefore read here directly as torques [N m] at the rotor shaft (not multiplied by any
normal force or radius).
"""

from __future__ import annotations

#: static (break-away) friction torque of the rig-1 rotor shaft [N m]
RIG1_STATIC = 0.003
#: kinetic (Coulomb) friction torque of the rig-1 rotor shaft [N m]
RIG1_KINETIC = 0.0023

RIG1_STATIC_SOURCE = (
    "thesis 4.5 (static friction 0.003, printed as a dimensionless coefficient; read as a "
    "torque in N m at the rotor shaft, which is what the SimMechanics joint stiction "
    "actuator of thesis 4.4 fig. 4.4.5 takes)"
)
RIG1_KINETIC_SOURCE = (
    "thesis 4.5 (kinetic friction .0023, printed as a dimensionless coefficient; read as a "
    "torque in N m at the rotor shaft, which is what the SimMechanics joint stiction "
    "actuator of thesis 4.4 fig. 4.4.5 takes)"
)
RIG1_VISCOUS_SOURCE = (
    "assumption: the thesis 4.4-4.5 SimMechanics friction model has static and kinetic "
    "friction only; viscous load friction is listed as negligible in thesis 3.5 table 3.5.1"
)
