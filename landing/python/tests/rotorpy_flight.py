"""A flight of the Python-wrapped lander in rotorpy's Multirotor, onto a
moving pad that rotorpy does not have: the harness the rotorpy suite flies.

rotorpy integrates the vehicle (rotor drag, induced inflow, translational
lift, parasitic drag, motor lag) at ``PLANT_STEP_S``; its own rate loop
(``cmd_ctbr``, gain ``k_w``) or the motors (``cmd_motor_speeds``) take the
lander's command, held over the control period. The pad is a square of side
``2 * PAD_HALF_SIZE_M`` moving by a given law; when the skids reach it, the
contact is recorded and the vehicle rides the pad (level, at the pad's
velocity) until its rotors lift more than its weight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from rotorpy.vehicles.multirotor import Multirotor

import dynamic_landing as dl
from dynamic_landing import rotorpy_bridge as bridge

CONTROL_PERIOD_S = 0.01
PLANT_STEP_S = 0.005
PAD_HALF_SIZE_M = 0.25
GEAR_HEIGHT_M = 0.1
MAX_FLIGHT_S = 45.0
AFTER_LANDED_S = 0.5
POSITION_SIGMA_M = 0.02
ATTITUDE_SIGMA_RAD = 0.005

# A pad's law: time -> (position of the pad surface's centre, velocity), ENU.
PadLaw = Callable[[float], tuple[np.ndarray, np.ndarray]]


def stationary(at: tuple[float, float, float]) -> PadLaw:
    p = np.array(at, dtype=float)
    return lambda t: (p.copy(), np.zeros(3))


def line(start: tuple[float, float, float], velocity_mps: tuple[float, float]) -> PadLaw:
    p0, v = np.array(start, dtype=float), np.array([*velocity_mps, 0.0])
    return lambda t: (p0 + v * t, v.copy())


def circle(centre: tuple[float, float, float], radius_m: float, speed_mps: float) -> PadLaw:
    c, w = np.array(centre, dtype=float), speed_mps / radius_m

    def law(t: float) -> tuple[np.ndarray, np.ndarray]:
        a = w * t
        p = c + radius_m * np.array([math.cos(a), math.sin(a), 0.0])
        return p, speed_mps * np.array([-math.sin(a), math.cos(a), 0.0])

    return law


@dataclass
class Contact:
    time_s: float
    on_pad: bool
    distance_m: float
    relative_speed_mps: float
    vertical_speed_mps: float
    tilt_deg: float


@dataclass
class Flight:
    phase: str
    time_s: float
    contacts: list[Contact] = field(default_factory=list)
    phases: list[tuple[float, str]] = field(default_factory=list)


def lander_config(quad_params: dict, rate_gain: float | None) -> dl.LanderConfig:
    """The robust preset for rotorpy's vehicle, told the sensors' noise and
    (through the rate loop) the loop's time constant. The NMPC's wall-clock
    limits are lifted, as in the Rust suite: on a shared test machine a
    timing fallback would test the machine, not the lander, and the flights
    would not repeat."""
    overrides = {
        "control_period_s": CONTROL_PERIOD_S,
        "solver_time_limit_s": 1.0,
        "tick_time_limit_s": 1.0,
        "estimator": {
            "vehicle_position_sigma_m": POSITION_SIGMA_M,
            "platform_position_sigma_m": POSITION_SIGMA_M,
            "vehicle_attitude_sigma_rad": ATTITUDE_SIGMA_RAD,
        },
        "descent": {"gear_height_m": GEAR_HEIGHT_M},
    }
    if rate_gain is not None:
        overrides["rate_loop"] = {"time_constant_s": 1.0 / rate_gain}
    return dl.LanderConfig(overrides, vehicle=bridge.vehicle_from_rotorpy(quad_params))


def _tilt_deg(q_xyzw: np.ndarray) -> float:
    x, y = q_xyzw[0], q_xyzw[1]
    # Body z's angle from world z: cos(tilt) = 1 - 2 (x^2 + y^2).
    return math.degrees(math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (x * x + y * y)))))


def _noisy_attitude(q_wxyz: list[float], rng: np.random.Generator) -> list[float]:
    # A small random rotation (w, x, y, z) composed on the true attitude.
    d = rng.normal(0.0, ATTITUDE_SIGMA_RAD, 3) / 2.0
    w1, x1, y1, z1 = q_wxyz
    w2, x2, y2, z2 = 1.0, *d
    q = [
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ]
    n = math.sqrt(sum(c * c for c in q))
    return [c / n for c in q]


class _Pad:
    """Contact of the skids with the moving pad."""

    def __init__(self, law: PadLaw, quad_params: dict):
        self.law, self.params, self.riding = law, quad_params, False

    def heading(self, t: float) -> float:
        _, v = self.law(t)
        return math.atan2(v[1], v[0]) if np.hypot(v[0], v[1]) > 1e-6 else 0.0

    def step(self, t: float, s: dict, flight: Flight) -> None:
        p, v = self.law(t)
        skids = s["x"][2] - GEAR_HEIGHT_M
        if self.riding:
            lift = self.params["k_eta"] * float(np.sum(np.square(s["rotor_speeds"])))
            if lift > self.params["mass"] * 9.81:
                self.riding = False
                return
            self._ride(s, p, v)
        elif skids <= p[2]:
            flight.contacts.append(self._contact(t, s, p, v))
            self.riding = flight.contacts[-1].on_pad
            if self.riding:
                self._ride(s, p, v)

    def _contact(self, t: float, s: dict, p: np.ndarray, v: np.ndarray) -> Contact:
        off = s["x"][:2] - p[:2]
        h = self.heading(t)
        along = math.cos(h) * off[0] + math.sin(h) * off[1]
        across = -math.sin(h) * off[0] + math.cos(h) * off[1]
        rel = s["v"] - v
        return Contact(
            time_s=t,
            on_pad=abs(along) <= PAD_HALF_SIZE_M and abs(across) <= PAD_HALF_SIZE_M,
            distance_m=float(np.hypot(*off)),
            relative_speed_mps=float(np.linalg.norm(rel)),
            vertical_speed_mps=float(rel[2]),
            tilt_deg=_tilt_deg(s["q"]),
        )

    def _ride(self, s: dict, p: np.ndarray, v: np.ndarray) -> None:
        s["x"][2] = p[2] + GEAR_HEIGHT_M
        s["v"] = v.copy()
        s["w"] = np.zeros(3)
        # Level, keeping the yaw, as rotorpy's own ground contact does.
        x, y, z, w = s["q"]
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        s["q"] = np.array([0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)])


def fly(
    law: PadLaw,
    quad_params: dict,
    abstraction: str,
    *,
    rate_gain: float | None = None,
    start_m: tuple[float, float, float] = (0.0, 0.0, 2.0),
    wind_mps: tuple[float, float, float] = (0.0, 0.0, 0.0),
    seed: int = 0,
) -> Flight:
    """One flight from ``start_m`` (at rest, level) onto the pad, in a
    steady wind (ENU, m/s) acting through rotorpy's drag."""
    params = dict(quad_params)
    if rate_gain is not None:
        params["k_w"] = rate_gain
    vehicle = Multirotor(params, control_abstraction=abstraction, aero=True)
    hover = bridge.hover_rotor_speed_radps(params)
    s = {
        "x": np.array(start_m, dtype=float),
        "v": np.zeros(3),
        "q": np.array([0.0, 0.0, 0.0, 1.0]),
        "w": np.zeros(3),
        "wind": np.array(wind_mps, dtype=float),
        "rotor_speeds": np.full(4, hover),
    }
    lander = dl.Lander(lander_config(quad_params, rate_gain))
    rng = np.random.default_rng(seed)
    pad, flight = _Pad(law, params), Flight(phase="", time_s=0.0)
    substeps = round(CONTROL_PERIOD_S / PLANT_STEP_S)
    t, landed_at = 0.0, None
    while t < MAX_FLIGHT_S and (landed_at is None or t < landed_at + AFTER_LANDED_S):
        position, attitude = bridge.measurements(s)
        platform, _ = law(t)
        out = lander.tick(
            t,
            vehicle_position_m=np.array(position) + rng.normal(0.0, POSITION_SIGMA_M, 3),
            vehicle_attitude=_noisy_attitude(attitude, rng),
            platform_position_m=platform + rng.normal(0.0, POSITION_SIGMA_M, 3),
        )
        if not flight.phases or flight.phases[-1][1] != out["phase"]:
            flight.phases.append((t, out["phase"]))
        if out["phase"] == "Landed" and landed_at is None:
            landed_at = t
        u = bridge.control(out["command"], abstraction, params)
        for _ in range(substeps):
            s = vehicle.step(s, u, PLANT_STEP_S)
            t += PLANT_STEP_S
            pad.step(t, s, flight)
        t = round(t / CONTROL_PERIOD_S) * CONTROL_PERIOD_S
    flight.phase, flight.time_s = lander.phase, t
    return flight
