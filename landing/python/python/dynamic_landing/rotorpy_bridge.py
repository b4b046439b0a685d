"""The lander and rotorpy (https://github.com/spencerfolk/rotorpy) together.

``vehicle_from_rotorpy`` turns one of rotorpy's ``quad_params`` dicts into
the lander's vehicle; ``measurements`` reads a rotorpy state as the
lander's tick arguments; ``control`` turns the lander's command into
rotorpy's control dict for its ``cmd_ctbr`` (collective thrust and body
rates, through rotorpy's rate loop) or ``cmd_motor_speeds`` abstraction.

rotorpy's world is ENU-like (z up) and its body frame FLU, as the lander's;
its quaternions are (x, y, z, w), the lander's (w, x, y, z). The rotors keep
rotorpy's order, so the lander's rotor thrusts index rotorpy's motors.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

__all__ = ["vehicle_from_rotorpy", "measurements", "control", "hover_rotor_speed_radps"]


def hover_rotor_speed_radps(quad_params: Mapping[str, Any], gravity_mps2: float = 9.81) -> float:
    """The rotor speed at which the four rotors carry the vehicle's weight, rad/s."""
    n = quad_params["num_rotors"]
    return math.sqrt(quad_params["mass"] * gravity_mps2 / (n * quad_params["k_eta"]))


def vehicle_from_rotorpy(
    quad_params: Mapping[str, Any], *, thrust_model_factor: float = 0.0, gravity_mps2: float = 9.81
) -> dict[str, Any]:
    """The lander's vehicle (a dict for ``LanderConfig(vehicle=...)``) from
    rotorpy's parameters: mass, inertia, rotor positions and spin
    directions, the thrust and drag-torque coefficients and their speed
    range, the motor time constant.

    rotorpy's drag is a parasitic term quadratic in airspeed plus rotor drag
    and induced inflow linear in it and in rotor speed; the lander's model
    is linear per axis, so this takes the rotor terms at hover speed plus the
    parasitic slope at 1 m/s. rotorpy's motors are quadratic in speed and it
    is commanded in speed or thrust, so the thrust model factor is 0 unless
    told otherwise.
    """
    if quad_params["num_rotors"] != 4:
        raise ValueError(f"the lander flies four rotors, not {quad_params['num_rotors']}")
    k_eta = float(quad_params["k_eta"])
    positions = list(quad_params["rotor_pos"].values())
    directions = list(quad_params["rotor_directions"])
    rotors = [
        {
            "position_m": [float(c) for c in p],
            # rotorpy's direction is the sign of the rotor's yaw torque on the body.
            "spin": "Clockwise" if d > 0 else "CounterClockwise",
        }
        for p, d in zip(positions, directions)
    ]
    hover = hover_rotor_speed_radps(quad_params, gravity_mps2)
    k_d, k_z = quad_params.get("k_d", 0.0), quad_params.get("k_z", 0.0)
    drag = [
        4 * k_d * hover + quad_params.get("c_Dx", 0.0),
        4 * k_d * hover + quad_params.get("c_Dy", 0.0),
        4 * k_z * hover + quad_params.get("c_Dz", 0.0),
    ]
    q = quad_params
    return {
        "mass_kg": float(q["mass"]),
        "inertia_kgm2": [
            [q["Ixx"], q["Ixy"], q["Ixz"]],
            [q["Ixy"], q["Iyy"], q["Iyz"]],
            [q["Ixz"], q["Iyz"], q["Izz"]],
        ],
        "gravity_mps2": gravity_mps2,
        "rotors": rotors,
        "thrust_coefficient": k_eta,
        "torque_coefficient": float(q["k_m"]),
        "rotor_thrust_min_n": k_eta * float(q["rotor_speed_min"]) ** 2,
        "rotor_thrust_max_n": k_eta * float(q["rotor_speed_max"]) ** 2,
        "motor_time_constant_s": float(q["tau_m"]),
        "drag_coefficient_nspm": [float(d) for d in drag],
        "thrust_model_factor": thrust_model_factor,
    }


def measurements(state: Mapping[str, Any]) -> tuple[list[float], list[float]]:
    """A rotorpy state's position (m, ENU) and attitude (w, x, y, z) for ``Lander.tick``."""
    x, y, z, w = (float(c) for c in state["q"])
    return [float(c) for c in state["x"]], [w, x, y, z]


def control(
    command: Mapping[str, Any], abstraction: str, quad_params: Mapping[str, Any]
) -> dict[str, Any]:
    """The lander's command as rotorpy's control dict.

    ``cmd_ctbr``: the collective thrust and the body-rate setpoint (FLU),
    for rotorpy's rate loop (``k_w``, tell the lander its time constant
    ``1 / k_w`` in ``rate_loop.time_constant_s``). ``cmd_motor_speeds``:
    each rotor's thrust as the speed that gives it. Motors off: zero thrust.
    """
    off = bool(command["motors_off"])
    if abstraction == "cmd_ctbr":
        rates = [0.0, 0.0, 0.0] if off else [float(c) for c in command["body_rate_flu_radps"]]
        return {"cmd_thrust": 0.0 if off else float(command["thrust_n"]), "cmd_w": rates}
    if abstraction == "cmd_motor_speeds":
        thrusts: Sequence[float] = command["rotor_thrusts_n"]
        k_eta = float(quad_params["k_eta"])
        speeds = [0.0 if off else math.sqrt(max(float(t), 0.0) / k_eta) for t in thrusts]
        return {"cmd_motor_speeds": speeds}
    raise ValueError(f"abstraction {abstraction!r}: the lander drives cmd_ctbr or cmd_motor_speeds")
