"""The Python-wrapped lander flown in rotorpy, an independent simulator:
its Multirotor and Hummingbird preset, the lander configured from that
preset's parameters alone (``rotorpy_bridge.vehicle_from_rotorpy``).

Each flight asserts a contact on the pad under ``MAX_CONTACT_SPEED_MPS``
that the lander declares landed, and prints the touchdown error and the
contact speed (``pytest -s`` shows them).
"""

import pytest
from rotorpy.vehicles.hummingbird_params import quad_params

import rotorpy_flight as rf

# A firm landing on skids.
MAX_CONTACT_SPEED_MPS = 0.5
# rotorpy's body-rate gain k_w, 1/s: a 40 ms rate loop, PX4's default on an
# X500-class vehicle (rotorpy's preset of 1 is a 1 s loop, which no
# multirotor flies with).
RATE_GAIN = 25.0

PADS = {
    "stationary": rf.stationary((2.0, 3.0, 0.2)),
    "line 0.5 m/s": rf.line((2.0, 3.0, 0.2), (0.4, 0.3)),
    "circle 1 m/s": rf.circle((2.0, 1.0, 0.2), 2.0, 1.0),
}
DRIVES = {"rate loop": ("cmd_ctbr", RATE_GAIN), "motor speeds": ("cmd_motor_speeds", None)}
# The slowest loop the lander is documented to handle: a 0.1 s time constant.
SLOW_RATE_GAIN = 10.0
WIND_MPS = (2.0, 0.0, 0.0)


@pytest.mark.parametrize("drive", DRIVES)
@pytest.mark.parametrize("pad", PADS)
def test_lands_on_the_pad(pad, drive):
    abstraction, gain = DRIVES[drive]
    check(pad, drive, rf.fly(PADS[pad], quad_params, abstraction, rate_gain=gain, seed=1))


@pytest.mark.parametrize("drive", DRIVES)
def test_lands_in_a_steady_wind(drive):
    abstraction, gain = DRIVES[drive]
    pad = "line 0.5 m/s"
    flight = rf.fly(PADS[pad], quad_params, abstraction, rate_gain=gain, wind_mps=WIND_MPS, seed=2)
    check(f"{pad}, wind 2 m/s", drive, flight)


def test_lands_through_a_slow_rate_loop():
    pad = "line 0.5 m/s"
    flight = rf.fly(PADS[pad], quad_params, "cmd_ctbr", rate_gain=SLOW_RATE_GAIN, seed=3)
    check(pad, f"rate loop gain {SLOW_RATE_GAIN:.0f}", flight)


def check(pad: str, drive: str, flight: rf.Flight) -> None:
    assert flight.contacts, f"{pad}, {drive}: no contact in {flight.time_s:.1f} s, phases {flight.phases}"
    c = flight.contacts[0]
    print(
        f"\nrotorpy {pad}, {drive}: touchdown error {c.distance_m:.3f} m, contact speed "
        f"{c.relative_speed_mps:.3f} m/s (vertical {c.vertical_speed_mps:.3f}), tilt {c.tilt_deg:.1f} deg, "
        f"at {c.time_s:.2f} s, {flight.phase}"
    )
    assert c.on_pad, f"{pad}, {drive}: {c}"
    assert c.relative_speed_mps < MAX_CONTACT_SPEED_MPS, f"{pad}, {drive}: {c}"
    assert len(flight.contacts) == 1, f"{pad}, {drive}: bounced: {flight.contacts}"
    assert flight.phase == "Landed", f"{pad}, {drive}: {flight.phases}"


def test_the_hummingbird_preset_is_rotorpys_vehicle():
    """The Rust preset and the bridge's reading of rotorpy's own file agree
    (the rotors in another order: PX4's and rotorpy's)."""
    import dynamic_landing as dl
    from dynamic_landing import rotorpy_bridge as bridge

    preset, read = dl.vehicle_preset("hummingbird"), bridge.vehicle_from_rotorpy(quad_params)
    for key in ["mass_kg", "thrust_coefficient", "torque_coefficient", "rotor_thrust_max_n",
                "rotor_thrust_min_n", "motor_time_constant_s", "gravity_mps2"]:
        assert preset[key] == pytest.approx(read[key], rel=1e-9), key
    flat = lambda m: [x for row in m for x in row]
    assert flat(preset["inertia_kgm2"]) == pytest.approx(flat(read["inertia_kgm2"]))
    # Linear drag: rounded to 0.01 N s/m in the preset.
    assert preset["drag_coefficient_nspm"] == pytest.approx(read["drag_coefficient_nspm"], abs=0.01)
    rotors = lambda v: sorted((tuple(round(c, 9) for c in r["position_m"]), r["spin"]) for r in v["rotors"])
    assert rotors(preset) == rotors(read)
