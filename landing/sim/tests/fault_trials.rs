//! Trials of the fault Monte Carlo (`cargo run --release --example
//! monte_carlo -- --faults`) that once ended unsafe, flown again with the
//! same set-up: each must now end with every contact safe (on the pad,
//! vertical speed at most 0.5 m/s, tilt at most 30 degrees), the issue's
//! definition (or none: an abort is safe). Each is named by its seed and
//! what took it down. (Seed 918, a rotor weakening in the flare, still
//! meets the pad at 0.506 m/s: a known limit, in the README.)

use landing::LanderConfig;
use landing_sim::{Scenario, ScenarioRanges, Simulation, with_random_faults};

/// The Monte Carlo's limits of a safe contact.
const UNSAFE_VERTICAL_MPS: f64 = 0.5;
const UNSAFE_TILT_DEG: f64 = 30.0;

fn fly_fault_trial(seed: u64) {
    fly_fault_trial_with(seed, |_, _| {});
}

/// [`fly_fault_trial`], with the set-up changed by `change` first.
fn fly_fault_trial_with(seed: u64, change: impl FnOnce(&mut Scenario, &mut LanderConfig)) {
    let (mut scenario, faults) = with_random_faults(ScenarioRanges::full().sample(seed), seed);
    let mut config = LanderConfig::robust();
    change(&mut scenario, &mut config);
    config.estimator.measurement_delay_s = scenario.vehicle_position.latency_s;
    // Test builds are unoptimised and share the machine: a timing
    // fallback would test the machine, not the lander.
    config.solver_time_limit_s = 1.0;
    config.tick_time_limit_s = 1.0;
    let r = Simulation::new(config, scenario)
        .expect("valid set-up")
        .run()
        .expect("the flight runs");
    for c in &r.contacts {
        assert!(
            c.on_pad
                && c.normal_speed_mps.abs() <= UNSAFE_VERTICAL_MPS
                && c.tilt_rad.to_degrees() <= UNSAFE_TILT_DEG,
            "seed {seed} {faults:?}: unsafe contact {c:?}; phases {:?}",
            r.phases
        );
    }
}

/// A rotor weakened 0.2 s before a go-around 0.2 m over the pad, sinking
/// at 0.9 m/s: the climb started at rest and the sink was not braked
/// (0.54 m/s at contact).
#[test]
fn seed_257_a_go_around_low_and_sinking_brakes() {
    fly_fault_trial(257);
}

/// A platform accelerating under a vehicle already on the pad: the
/// filter took the pad's drag for disturbances, and the go-around flew
/// against them, back onto the pad at 0.62 m/s.
#[test]
fn seed_529_leaving_the_pad_forgets_the_pads_push() {
    fly_fault_trial(529);
}

/// A noise burst that began mid-descent: the estimate 10 cm high met the
/// pad 0.4 s early at 0.52 m/s.
#[test]
fn seed_1161_a_noise_burst_mid_descent_goes_around() {
    fly_fault_trial(1161);
}

/// Platform measurements lost while the vehicle flew with a platform at
/// 2.8 m/s: the hold stepped to a standstill, and the vehicle, a rotor
/// weak, tilted into the ground at 2.3 m/s.
#[test]
fn seed_1680_a_hold_from_speed_brakes() {
    fly_fault_trial(1680);
}

/// A noise burst (0.012 m to 0.06 m) on sensors the lander is configured
/// for at 0.1 m, under the configured sigma's ratio: nothing holds the
/// descent off, and it meets the pad safely through the burst.
#[test]
fn seed_2248_a_burst_on_a_quiet_sensor_is_landed_through() {
    fly_fault_trial(2248);
}

/// The one fault trial of 2500 still unsafe from positions alone: the
/// platform starts accelerating at 2 m/s^2 half a second before the skids
/// reach the deck, and the vehicle comes down 0.38 m off the pad's centre
/// (a detection limit under its 0.086 m noise: the README). With the
/// platform's own velocity (sigma 0.05 m/s, over the platform position's
/// link) every contact is safe.
#[test]
fn seed_770_is_safe_when_the_platform_sends_its_velocity() {
    fly_fault_trial_with(770, |scenario, config| {
        scenario.platform_velocity = Some(scenario.platform_velocity_sensor(0.05));
        config.estimator.platform_velocity_sigma_mps = 0.05;
    });
}

/// A vehicle a tenth lighter than its model brakes harder than planned at
/// the end of the quintic and comes out of it 18 cm above the flare, its
/// estimate lagging the rebound: pulled onto the time-anchored sinking
/// target, it met the pad at 0.61 m/s. The flare now sinks from the
/// vehicle's own height at the sink rate.
#[test]
fn seed_464_a_vehicle_above_its_flare_sinks_from_where_it_is() {
    fly_fault_trial(464);
}
