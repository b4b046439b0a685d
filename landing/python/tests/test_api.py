"""The Python boundary: configurations from dicts and JSON, ticks from
sequences and numpy arrays, and every bad input a Python exception."""

import json
import math
import threading

import numpy as np
import pytest

import dynamic_landing as dl

FIRST = dict(
    vehicle_position_m=[2.0, 2.0, 2.0],
    vehicle_attitude=[1.0, 0.0, 0.0, 0.0],
    platform_position_m=[4.0, 6.0, 0.1],
)
# 10 ms of hover, as an IMU integrates it (the paper's vehicle: g = 9.8).
HOVER_IMU = dict(interval_s=0.01, delta_angle_rad=[0.0, 0.0, 0.0], delta_velocity_mps=[0.0, 0.0, 0.098])


def test_a_partial_dict_changes_only_what_it_names():
    config = dl.LanderConfig({"horizon": 40, "descent": {"duration_s": 2.5}})
    d, robust = config.to_dict(), dl.LanderConfig().to_dict()
    assert d["horizon"] == 40 and d["descent"]["duration_s"] == 2.5
    d["horizon"], d["descent"]["duration_s"] = robust["horizon"], robust["descent"]["duration_s"]
    assert d == robust


def test_configurations_round_trip_through_dicts_and_json():
    presets = [dl.LanderConfig(preset=p) for p in ["robust", "ship", "paper"]]
    for config in presets:
        assert dl.LanderConfig(config.to_dict()) == config
        assert dl.LanderConfig(config.to_json()) == config
    assert presets[0] == dl.LanderConfig()
    assert presets[1] != presets[0] and presets[2] != presets[0]
    assert presets[1].to_dict()["estimator"]["deck"]["shortest_period_s"] == 3.0


def test_matrices_are_rows_in_and_out():
    d = dl.LanderConfig().to_dict()
    inertia = d["vehicle"]["inertia_kgm2"]
    assert len(inertia) == 3 and all(len(r) == 3 for r in inertia)
    inertia[0][1] = inertia[1][0] = 1e-4
    back = dl.LanderConfig({"vehicle": {"inertia_kgm2": inertia}}).to_dict()
    assert back["vehicle"]["inertia_kgm2"] == inertia


def test_an_enum_takes_another_variant():
    assert dl.LanderConfig({"condensing": {"Partial": 8}}).to_dict()["condensing"] == {"Partial": 8}
    ekf = dl.LanderConfig({"estimator": {"method": "Extended"}})
    assert ekf.to_dict()["estimator"]["method"] == "Extended"
    dl.Lander(ekf)
    with pytest.raises(dl.InvalidConfig, match="NoSuchFilter"):
        dl.LanderConfig({"estimator": {"method": {"NoSuchFilter": {}}}})


def test_a_vehicle_from_what_a_user_knows_lands_in_validation():
    v = dl.vehicle(1.2, 0.2, 8.0, thrust_model_factor=0.35)
    assert v["mass_kg"] == 1.2 and v["thrust_model_factor"] == 0.35
    config = dl.LanderConfig(vehicle=v)
    config.validate()
    # The thrust map follows the vehicle.
    assert config.to_dict()["thrust_map"]["max_thrust_n"] == pytest.approx(32.0)
    assert config.vehicle == v


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"horizn": 40}, "horizn"),
        ({"descent": {"duration": 2.0}}, "descent.duration"),
        ({"horizon": "long"}, "horizon"),
        ('{"horizon": ', "EOF"),
    ],
)
def test_a_bad_configuration_names_what_is_wrong(overrides, message):
    with pytest.raises(dl.InvalidConfig, match=message):
        dl.LanderConfig(overrides)


def test_lander_errors_are_python_exceptions_with_the_rust_message():
    with pytest.raises(dl.InvalidConfig, match="invalid configuration `control_period_s`"):
        dl.Lander(dl.LanderConfig({"control_period_s": -0.01}))
    heavy = dl.vehicle(2.0, 0.25, 4.0)  # 16 N of thrust for 19.6 N of weight
    with pytest.raises(dl.CannotLand, match="cannot land") as e:
        dl.LanderConfig(vehicle=heavy).validate()
    assert isinstance(e.value, dl.LanderError)
    with pytest.raises(dl.InvalidVehicle):
        dl.vehicle(-1.0, 0.25, 10.0)
    with pytest.raises(dl.InvalidVehicle):
        dl.vehicle_preset("no such vehicle")
    with pytest.raises(dl.InvalidConfig):
        dl.LanderConfig(preset="fastest")


def test_ticks_take_sequences_and_numpy_arrays_alike():
    a, b = dl.Lander(), dl.Lander()
    out_a = a.tick(0.0, **FIRST)
    out_b = b.tick(
        0.0,
        vehicle_position_m=np.array(FIRST["vehicle_position_m"]),
        vehicle_attitude=np.array(FIRST["vehicle_attitude"], dtype=np.float32),
        platform_position_m=tuple(FIRST["platform_position_m"]),
    )
    assert out_a == out_b
    assert out_a["phase"] == "Settle" and a.phase == "Settle"
    c = out_a["command"]
    assert set(c) >= {"thrust_n", "body_rate_flu_radps", "body_rate_frd_radps", "rotor_thrusts_n", "throttle"}
    assert all(math.isfinite(x) for x in c["body_rate_flu_radps"])
    json.dumps(out_a)  # plain Python objects


def test_a_flight_of_ticks_leaves_settle():
    lander = dl.Lander()
    for k in range(100):
        out = lander.tick(0.01 * k, **FIRST)
    assert out["phase"] == "Approach"
    assert out["command"]["thrust_n"] > 0.0


@pytest.mark.parametrize(
    "kwargs, error",
    [
        (dict(vehicle_position_m=[math.nan, 0.0, 1.0]), dl.BadMeasurement),
        (dict(vehicle_attitude=[0.0, 0.0, 0.0, 0.0]), dl.BadMeasurement),
        (dict(platform_position_m=[0.0, math.inf, 0.0]), dl.BadMeasurement),
        (dict(vehicle_position_m=[1.0, 2.0]), ValueError),
        (dict(vehicle_position_m=np.zeros((3, 3))), TypeError),
        (dict(vehicle_attitude="wxyz"), TypeError),
        (dict(platform_velocity_mps={"x": 1.0}), TypeError),
        (dict(vehicle_position_m=5.0), TypeError),
        (dict(sample_times={"platform_position_s": 0.02}), dl.BadMeasurement),
        (dict(sample_times={"platform_position_s": math.nan}), dl.BadMeasurement),
        (dict(sample_times={"platform_position_time": 0.0}), TypeError),
        (dict(sample_times={"platform_position_s": "now"}), TypeError),
        (dict(imu={**HOVER_IMU, "interval_s": 0.0}), dl.BadMeasurement),
        (dict(imu={**HOVER_IMU, "delta_angle_rad": [0.0, math.nan, 0.0]}), dl.BadMeasurement),
        (dict(imu={**HOVER_IMU, "delta_angle_rad": [0.0, 0.0, 1.0]}), dl.BadMeasurement),
        (dict(imu={"interval_s": 0.01}), TypeError),
        (dict(range_m=-0.2), dl.BadMeasurement),
        (dict(pad_in_camera_m=[0.0, math.inf, 1.0]), dl.BadMeasurement),
        (dict(pad_in_camera_m=[0.0, 1.0]), ValueError),
        (dict(imu={**HOVER_IMU, "gyro": [0.0, 0.0, 0.0]}), TypeError),
        (dict(**FIRST, vehicle_position_accuracy_m=[0.02, math.nan]), dl.BadMeasurement),
        (dict(**FIRST, platform_position_accuracy_m=[0.0, 0.05]), dl.BadMeasurement),
        (dict(vehicle_position_accuracy_m=[0.02, 0.04]), dl.BadMeasurement),
        (dict(**FIRST, vehicle_position_accuracy_m=[0.02]), ValueError),
    ],
)
def test_bad_input_raises_and_leaves_the_lander_as_it_was(kwargs, error):
    lander, twin = dl.Lander(), dl.Lander()
    lander.tick(0.0, **FIRST)
    twin.tick(0.0, **FIRST)
    with pytest.raises(error):
        lander.tick(0.01, **kwargs)
    assert lander.tick(0.01, **FIRST) == twin.tick(0.01, **FIRST)


def test_a_late_sample_is_fused_at_its_time_within_the_horizon():
    config = dl.LanderConfig({"estimator": {"fusion_horizon_s": 0.05}})
    lander = dl.Lander(config)
    lander.tick(0.0, **FIRST)
    for k in range(1, 20):
        t = 0.01 * k
        out = lander.tick(t, **FIRST, sample_times={"platform_position_s": max(t - 0.03, 0.0)})
    assert out["telemetry"]["late_samples"] == 0
    # A platform sample behind the filter is fused against the platform's
    # state predicted back to its time; a vehicle sample that old is
    # refused and counted.
    out = lander.tick(0.2, **FIRST, sample_times={"platform_position_s": 0.1})
    assert out["telemetry"]["late_samples"] == 0
    out = lander.tick(0.21, **FIRST, sample_times={"vehicle_position_s": 0.1})
    assert out["telemetry"]["late_samples"] == 1


def test_an_imu_drives_the_prediction():
    config = dl.LanderConfig({"estimator": {"prediction": "Imu"}})
    lander, rotor_model = dl.Lander(config), dl.Lander()
    for l in (lander, rotor_model):
        l.tick(0.0, **FIRST)
    # The IMU says the vehicle is sinking at 1 m/s^2: the IMU's estimate
    # sinks, the rotor model's (hover commanded) does not.
    sinking = {**HOVER_IMU, "delta_velocity_mps": [0.0, 0.0, 0.01 * (9.8 - 1.0)]}
    for k in range(1, 11):
        out = lander.tick(0.01 * k, imu=sinking)
        model = rotor_model.tick(0.01 * k, imu=sinking)
    assert out["telemetry"]["vehicle"][9] < -0.08
    assert abs(model["telemetry"]["vehicle"][9]) < 0.02


def test_time_and_order_are_checked():
    lander = dl.Lander()
    with pytest.raises(dl.NotInitialised):
        lander.tick(0.0, vehicle_position_m=[0.0, 0.0, 1.0])
    lander.tick(0.0, **FIRST)
    for t in [0.0, -1.0, math.nan]:
        with pytest.raises(dl.TimeNotIncreasing):
            lander.tick(t, **FIRST)
    with pytest.raises(TypeError):
        lander.tick("soon", **FIRST)
    with pytest.raises(dl.CommandRefused):
        lander.take_off()
    with pytest.raises(dl.CommandRefused):
        lander.resume()


def test_a_lander_is_usable_from_another_thread():
    lander, outs = dl.Lander(), []
    worker = threading.Thread(target=lambda: outs.append(lander.tick(0.0, **FIRST)))
    worker.start()
    worker.join()
    assert outs and outs[0]["phase"] == "Settle"


def test_a_simulated_trial_is_judged_as_monte_carlo_judges_it():
    trial = dl.simulate_trial(3, {"paper": True, "no_deadline": True})
    assert trial["seed"] == 3 and trial["outcome"] == "success" and trial["landed"]
    assert 0.0 <= trial["touchdown_error_m"] < 0.25
    assert dl.simulate_trial(3, {"paper": True, "no_deadline": True}) == trial
    with pytest.raises(dl.InvalidConfig, match="trial spec"):
        dl.simulate_trial(3, {"papr": True})
    with pytest.raises(dl.InvalidConfig, match="trial spec"):
        dl.simulate_trial(3, {"actuation": "jet"})
    with pytest.raises(OverflowError):
        dl.simulate_trial(-1)
