"""The plant: drive train (motors, pulleys, tendons, friction) and the ODE ẋ = f(x, u, p)."""

from wristdyn.drivetrain import DriveTrain
from wristdyn.plant.plant import Plant, PlantTerms

__all__ = ["DriveTrain", "Plant", "PlantTerms"]
