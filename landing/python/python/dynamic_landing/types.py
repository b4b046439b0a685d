"""Type names of the lander's data, for annotations: the phases, what
``Lander.tick`` takes and returns, and ``simulate_trial``'s record."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Literal, Sequence, TypedDict

__all__ = ["Command", "ImuSample", "Output", "Phase", "SampleTimes", "TrialRecord", "Vector"]

Phase = Literal[
    "Settle",
    "Approach",
    "Track",
    "Descend",
    "Touchdown",
    "Landed",
    "GoAround",
    "Hold",
    "TakeOff",
    "MotorsOff",
]

if TYPE_CHECKING:
    import numpy.typing

    Vector = Sequence[float] | numpy.typing.NDArray[Any]
else:
    # numpy is not needed at run time: an array is a sequence to the lander.
    Vector = Sequence[float]


class SampleTimes(TypedDict, total=False):
    """When a tick's samples were taken, s, on the clock of its ``time_s``
    (at most that); one left out was taken the configured measurement
    delay before the tick."""

    vehicle_position_s: float
    vehicle_attitude_s: float
    platform_position_s: float
    platform_velocity_s: float
    pad_in_camera_s: float
    range_s: float
    platform_attitude_s: float
    platform_rates_s: float


class ImuSample(TypedDict):
    """What the IMU integrated since the previous tick, body FLU (PX4's
    ``vehicle_imu``): the interval, s, and the delta angle (rad) and delta
    velocity (m/s) over it."""

    interval_s: float
    delta_angle_rad: Vector
    delta_velocity_mps: Vector


class Command(TypedDict):
    """What goes to the vehicle this tick (FLU body; N, N m, rad/s)."""

    thrust_n: float
    torque_nm: tuple[float, float, float]
    rotor_thrusts_n: tuple[float, float, float, float]
    body_rate_flu_radps: tuple[float, float, float]
    body_rate_frd_radps: tuple[float, float, float]
    throttle: float
    motors_off: bool


class Output(TypedDict):
    """One tick's answer; ``telemetry`` holds the estimates, the solver's
    report, the abort reason and the descent's refusals (the Rust
    ``landing::Telemetry``)."""

    command: Command
    phase: Phase
    telemetry: dict[str, Any]


class TrialRecord(TypedDict):
    """One simulated trial, as ``monte_carlo --json`` writes it, and whether it landed."""

    seed: int
    scenario: str
    outcome: str
    landed: bool
    touchdown_error_m: float | None
    rel_speed_mps: float | None
    tilt_deg: float | None
    time_error_s: float | None
    vertical_speed_mps: float | None
    go_arounds: int
    faults: list[str]
    offset_m: tuple[float, float] | None
