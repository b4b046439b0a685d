"""Land a multirotor on a moving platform.

The Rust ``landing`` crate's state machine behind one call per tick:
``Lander(config).tick(time_s, ...)`` with whatever measurements arrived,
answering with the command (collective thrust, body-rate setpoint, rotor
thrusts, throttle), the phase and telemetry. ENU world and FLU body
frames, Hamilton quaternions (w, x, y, z). See docs/python.md.
"""

from . import types
from ._native import (
    BadMeasurement,
    CannotLand,
    CommandRefused,
    ControllerError,
    EstimatorError,
    InvalidConfig,
    InvalidVehicle,
    Lander,
    LanderConfig,
    LanderError,
    NotInitialised,
    TimeNotIncreasing,
    __version__,
    simulate_trial,
    vehicle,
    vehicle_preset,
)

__all__ = [
    "BadMeasurement",
    "CannotLand",
    "CommandRefused",
    "ControllerError",
    "EstimatorError",
    "InvalidConfig",
    "InvalidVehicle",
    "Lander",
    "LanderConfig",
    "LanderError",
    "NotInitialised",
    "TimeNotIncreasing",
    "__version__",
    "simulate_trial",
    "types",
    "vehicle",
    "vehicle_preset",
]
