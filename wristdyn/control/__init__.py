"""Sampled-data control for the wristdyn rigs (thesis ch. 2, 3.4-3.8, 5.3, 5.7).

Every controller, filter and observer is a frozen parameter dataclass with a discrete
step map ``step(x_c, inputs…, p=None) -> (x_c_next, output)`` and ``init_state()``, written
once for numpy floats and CasADi symbols (see :mod:`wristdyn.control.base`).
"""

from wristdyn.control.base import StepMap
from wristdyn.control.butterworth import ButterworthLowpass
from wristdyn.control.cascade import CascadeController
from wristdyn.control.nonlinear import (
    DeadZone,
    Saturation,
    StaticNonlinearity,
    dead_zone,
    dead_zone_smooth,
    saturation,
    saturation_smooth,
)
from wristdyn.control.observer import (
    FrictionFeedforward,
    LuenbergerObserver,
    ObserverController,
    bass_gura_feedback,
    bass_gura_observer,
    motor_plant,
    thesis_gains,
    zoh,
)
from wristdyn.control.pid import PID
from wristdyn.control.sensors import (
    ADC,
    IncrementalEncoder,
    Potentiometer,
    Tachogenerator,
    gaussian_noise,
)
from wristdyn.control.tuning import (
    CriticalGain,
    ZieglerNichols,
    continuous_critical_gain,
    motor_velocity_tf,
    routh_array,
    sampled_critical_gain,
    sampled_loop,
    ziegler_nichols,
)

__all__ = [
    "ADC",
    "PID",
    "ButterworthLowpass",
    "CascadeController",
    "CriticalGain",
    "DeadZone",
    "FrictionFeedforward",
    "IncrementalEncoder",
    "LuenbergerObserver",
    "ObserverController",
    "Potentiometer",
    "Saturation",
    "StaticNonlinearity",
    "StepMap",
    "Tachogenerator",
    "ZieglerNichols",
    "bass_gura_feedback",
    "bass_gura_observer",
    "continuous_critical_gain",
    "dead_zone",
    "dead_zone_smooth",
    "gaussian_noise",
    "motor_plant",
    "motor_velocity_tf",
    "routh_array",
    "sampled_critical_gain",
    "sampled_loop",
    "saturation",
    "saturation_smooth",
    "thesis_gains",
    "ziegler_nichols",
    "zoh",
]
