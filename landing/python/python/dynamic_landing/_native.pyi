"""Type stubs of the compiled half of ``dynamic_landing``."""

from typing import Any, Literal, Mapping, Sequence, TypedDict

import numpy.typing

__version__: str

Vector = Sequence[float] | numpy.typing.NDArray[Any]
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

class Command(TypedDict):
    """What goes to the vehicle this tick (FLU body, N, N m, rad/s)."""

    thrust_n: float
    torque_nm: tuple[float, float, float]
    rotor_thrusts_n: tuple[float, float, float, float]
    body_rate_flu_radps: tuple[float, float, float]
    body_rate_frd_radps: tuple[float, float, float]
    throttle: float
    motors_off: bool

class Output(TypedDict):
    """One tick's answer; ``telemetry`` holds the estimates, the solver's
    report, the abort reason and the descent's refusals (see the Rust
    ``landing::Telemetry``)."""

    command: Command
    phase: Phase
    telemetry: dict[str, Any]

class LanderConfig:
    """The lander's configuration: ``overrides`` (a dict naming only what
    it changes, or JSON text) over ``preset``, for ``vehicle`` if given.
    Unknown keys and values of the wrong type raise ``InvalidConfig``;
    ranges are checked by ``validate()`` and ``Lander()``."""

    def __init__(
        self,
        overrides: Mapping[str, Any] | str | None = None,
        *,
        preset: Literal["robust", "paper"] = "robust",
        vehicle: Mapping[str, Any] | None = None,
    ) -> None: ...
    def with_vehicle(self, vehicle: Mapping[str, Any]) -> LanderConfig: ...
    def validate(self) -> None: ...
    def to_dict(self) -> dict[str, Any]: ...
    def to_json(self) -> str: ...
    @property
    def vehicle(self) -> dict[str, Any]: ...
    def __eq__(self, other: object) -> bool: ...

class Lander:
    """The landing state machine, ticked once per control period."""

    def __init__(self, config: LanderConfig | None = None) -> None: ...
    def tick(
        self,
        time_s: float,
        vehicle_position_m: Vector | None = None,
        vehicle_attitude: Vector | None = None,
        platform_position_m: Vector | None = None,
        platform_velocity_mps: Vector | None = None,
    ) -> Output: ...
    @property
    def phase(self) -> Phase: ...
    @property
    def config(self) -> LanderConfig: ...
    def abort(self) -> None: ...
    def hold(self) -> None: ...
    def resume(self) -> None: ...
    def motors_off(self) -> None: ...
    def take_off(self) -> None: ...

def vehicle(
    mass_kg: float,
    arm_length_m: float,
    rotor_thrust_max_n: float,
    *,
    thrust_model_factor: float | None = None,
    inertia_kgm2: Sequence[Sequence[float]] | None = None,
    rotor_positions_m: Sequence[Sequence[float]] | None = None,
    motor_time_constant_s: float | None = None,
    idle_thrust_fraction: float | None = None,
    torque_to_thrust_m: float | None = None,
    rotor_speed_max_radps: float | None = None,
    drag_coefficient_nspm: Sequence[float] | None = None,
    gravity_mps2: float | None = None,
) -> dict[str, Any]: ...
def vehicle_preset(name: Literal["paper", "x500", "hummingbird"]) -> dict[str, Any]: ...

class TrialRecord(TypedDict):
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

def simulate_trial(
    seed: int, spec: Mapping[str, Any] | None = None, config: LanderConfig | None = None
) -> TrialRecord: ...

class LanderError(Exception): ...
class InvalidConfig(LanderError): ...
class CannotLand(LanderError): ...
class InvalidVehicle(LanderError): ...
class EstimatorError(LanderError): ...
class ControllerError(LanderError): ...
class TimeNotIncreasing(LanderError): ...
class BadMeasurement(LanderError): ...
class NotInitialised(LanderError): ...
class CommandRefused(LanderError): ...
