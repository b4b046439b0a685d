"""Type stubs of the compiled half of ``dynamic_landing``."""

from typing import Any, Literal, Mapping, Sequence, final

from .types import ImuSample, Output, Phase, SampleTimes, TrialRecord, Vector

__version__: str
__all__ = [
    "LanderConfig",
    "Lander",
    "vehicle",
    "vehicle_preset",
    "simulate_trial",
    "LanderError",
    "InvalidConfig",
    "CannotLand",
    "InvalidVehicle",
    "EstimatorError",
    "ControllerError",
    "TimeNotIncreasing",
    "BadMeasurement",
    "NotInitialised",
    "CommandRefused",
    "__version__",
]

@final
class LanderConfig:
    """The lander's configuration: ``overrides`` (a dict naming only what
    it changes, or JSON text) over ``preset``, for ``vehicle`` if given.
    Unknown keys and values of the wrong type raise ``InvalidConfig``;
    ranges are checked by ``validate()`` and ``Lander()``."""

    def __new__(
        cls,
        overrides: Mapping[str, Any] | str | None = None,
        *,
        preset: Literal["robust", "ship", "paper"] = "robust",
        vehicle: Mapping[str, Any] | None = None,
    ) -> LanderConfig: ...
    def with_vehicle(self, vehicle: Mapping[str, Any]) -> LanderConfig: ...
    def validate(self) -> None: ...
    def to_dict(self) -> dict[str, Any]: ...
    def to_json(self) -> str: ...
    @property
    def vehicle(self) -> dict[str, Any]: ...
    def __eq__(self, other: object, /) -> bool: ...

@final
class Lander:
    """The landing state machine, ticked once per control period."""

    def __new__(cls, config: LanderConfig | None = None) -> Lander: ...
    def tick(
        self,
        time_s: float,
        vehicle_position_m: Vector | None = None,
        vehicle_attitude: Vector | None = None,
        platform_position_m: Vector | None = None,
        platform_velocity_mps: Vector | None = None,
        pad_in_camera_m: Vector | None = None,
        range_m: float | None = None,
        sample_times: SampleTimes | None = None,
        imu: ImuSample | None = None,
        platform_attitude: Vector | None = None,
        platform_rates_radps: Vector | None = None,
        vehicle_position_accuracy_m: Vector | None = None,
        platform_position_accuracy_m: Vector | None = None,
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
