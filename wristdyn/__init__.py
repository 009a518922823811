"""wristdyn: dynamics, tendon transmission, control and identification of tendon-driven wrists."""

from wristdyn.exceptions import WristdynError

__version__ = "0.1.0"

__all__ = ["WristdynError", "__version__"]
