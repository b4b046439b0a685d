//! The control loop allocates nothing after construction: a counting global
//! allocator watches ticks of the NMPC (default backend) on the quadrotor,
//! and whole lander ticks through every phase of a simulated landing, a
//! take-off and a second landing.
// A counting global allocator is the one way to watch allocations.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use landing::control::{QuadNmpcModel, paper_nmpc_config, reference_state};
use nalgebra::Vector3;
use nmpc::{Backend, Condensing, Nmpc, Reference};
use quad_model::{QuadParams, Quadrotor, State};

struct Counting;

thread_local! {
    // Per thread: the test harness runs tests on parallel threads.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn the_counter_counts() {
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 64]);
    assert!(allocations() > before && v.len() == 64);
}

#[test]
fn lander_ticks_allocate_nothing() {
    replay_without_allocating(false, false);
}

#[test]
fn lander_ticks_on_an_imu_allocate_nothing() {
    replay_without_allocating(true, false);
}

#[test]
fn lander_ticks_over_a_heaving_deck_allocate_nothing() {
    replay_without_allocating(false, true);
}

/// Flies a landing, a take-off and a second landing once to record the
/// measurement stream (every sensor, the platform's velocity too, and with
/// `imu` the IMU's samples driving the prediction, a camera on the pad, a
/// rangefinder and the platform judged steady or manoeuvring), then replays it into a
/// fresh lander under the counter (the simulator itself may allocate),
/// taking off where the flight did. With `deck`, from a heaving deck with
/// `LanderConfig::ship()` (the deck predicted, the touchdown time searched).
fn replay_without_allocating(imu: bool, deck: bool) {
    use landing::{Lander, LanderConfig, LanderInput, Phase};
    use landing_sim::{ImuSpec, PlatformMotion, Scenario, Simulation};
    let mut config = {
        let mut c = if deck {
            LanderConfig::ship()
        } else {
            LanderConfig::default()
        };
        c.horizon = 20;
        // No wall-clock deadline: the replay must take the flight's path
        // however loaded the machine is.
        c.solver_time_limit_s = landing_sim::trial::NO_DEADLINE_S;
        c.tick_time_limit_s = landing_sim::trial::NO_DEADLINE_S;
        c
    };
    config.estimator.platform_velocity_sigma_mps = 0.05;
    if imu {
        // The platform judged steady or manoeuvring, its two models' noises
        // blended each sample.
        config.estimator.platform_model = landing::estimator::PlatformModel::SteadyOrManoeuvring;
        config.estimator.platform_manoeuvre_sigma = 4.0;
    }
    // The platform's samples 30 ms late, the vehicle's on time: the filter
    // runs 50 ms behind, and samples wait in its queue.
    config.estimator.fusion_horizon_s = 0.05;
    let mut scenario = Scenario {
        max_time_s: 30.0,
        take_off_after_landed_s: Some(1.0),
        ..Scenario::with_motion(3, PlatformMotion::Stationary)
    };
    if deck {
        let sea = landing_sim::SeaState {
            significant_heave_m: 0.2,
            heave_period_s: 7.0,
            significant_pitch_rad: 1f64.to_radians(),
            pitch_period_s: 6.0,
            significant_roll_rad: 1f64.to_radians(),
            roll_period_s: 8.0,
        };
        let motion = landing_sim::DeckMotion::draw(
            &sea,
            1.0,
            0.0,
            nalgebra::Vector3::new(-2.0, 0.0, 0.0),
            &mut landing_sim::Rng::new(5),
        );
        scenario.platform = PlatformMotion::Deck(motion);
        // The deck a metre above the sea, which its swell must not reach.
        scenario.platform_start_m.z = 1.0;
        scenario.vehicle_start_m.z += 1.0;
        scenario.max_time_s = 90.0;
    }
    scenario.platform_velocity = Some(scenario.platform_velocity_sensor(0.05));
    scenario.platform_position.latency_s = 0.03;
    // Reported accuracies, so that re-referring the noise is replayed too.
    scenario.platform_position.accuracy_report = Some(1.2);
    scenario.vehicle_position.accuracy_report = Some(0.9);
    if let Some(v) = &mut scenario.platform_velocity {
        v.latency_s = 0.03;
    }
    if imu {
        let mut spec = ImuSpec::ideal();
        spec.gyro_noise_radps_per_sqrt_hz = 0.002;
        spec.accel_noise_mps2_per_sqrt_hz = 0.03;
        spec.accel_bias_mps2 = nalgebra::Vector3::new(0.05, -0.03, 0.08);
        scenario.imu = Some(spec);
        // And the sensors that see the pad.
        scenario.camera = Some(landing_sim::CameraSpec {
            sensor: landing_sim::SensorSpec {
                rate_hz: 25.0,
                latency_s: 0.04,
                ..landing_sim::SensorSpec::gaussian(0.01)
            },
            half_fov_rad: 0.7,
            min_range_m: 0.3,
            max_range_m: 6.0,
            detection_probability: 0.95,
        });
        scenario.rangefinder = Some(landing_sim::RangefinderSpec {
            sensor: landing_sim::SensorSpec {
                rate_hz: 50.0,
                ..landing_sim::SensorSpec::gaussian(0.02)
            },
            max_range_m: 10.0,
        });
        config.estimator.prediction = landing::estimator::Prediction::Imu;
        config.estimator.imu = spec.lander_config();
    }
    let flight = Simulation::new(config.clone(), scenario)
        .unwrap()
        .run()
        .unwrap();
    let inputs: Vec<LanderInput> = flight.log.iter().map(|row| row.input).collect();
    assert!(inputs.iter().any(|i| i.platform_velocity_mps.is_some()));
    assert!(
        inputs
            .iter()
            .any(|i| i.platform_position_accuracy_m.is_some())
    );
    assert_eq!(inputs.iter().any(|i| i.imu.is_some()), imu);
    assert_eq!(inputs.iter().any(|i| i.pad_in_camera_m.is_some()), imu);
    assert_eq!(inputs.iter().any(|i| i.range_m.is_some()), imu);
    let take_off_after: Vec<bool> = flight
        .log
        .windows(2)
        .map(|w| w[0].output.phase == Phase::Landed && w[1].output.phase == Phase::TakeOff)
        .chain([false])
        .collect();
    let mut lander = Lander::new(config).unwrap();
    let mut phases = Vec::with_capacity(32);
    let before = allocations();
    for (input, &take_off) in inputs.iter().zip(&take_off_after) {
        let out = lander.tick(input).unwrap();
        if phases.last() != Some(&out.phase) && phases.len() < phases.capacity() {
            phases.push(out.phase);
        }
        if take_off {
            lander.take_off().unwrap();
        }
    }
    let during = allocations() - before;
    let landings = phases.iter().filter(|p| **p == Phase::Landed).count();
    assert!(
        phases.contains(&Phase::Descend) && phases.contains(&Phase::TakeOff) && landings >= 2,
        "the replay lands, takes off and lands again: {phases:?}"
    );
    assert_eq!(
        during,
        0,
        "allocations over {} ticks through {phases:?}",
        inputs.len()
    );
}

#[test]
fn nmpc_ticks_allocate_nothing() {
    assert_eq!(allocations_in_ticks(Backend::Riccati), 0);
}

/// Clarabel 0.11.1 rebuilds its solve timers' nested maps on every solve:
/// one allocation per QP, inside Clarabel. Everything around it is ours and
/// allocates nothing, which this bound would catch.
#[test]
fn clarabel_ticks_allocate_only_inside_clarabel() {
    assert!(allocations_in_ticks(Backend::Clarabel) <= 49);
}

/// Allocations during 49 real-time ticks after the cold one.
fn allocations_in_ticks(backend: Backend) -> usize {
    let quad = Quadrotor::new(QuadParams::paper()).unwrap();
    let mut config = paper_nmpc_config(&quad, 40, Condensing::default());
    config.backend = backend;
    config.solver.time_limit_s = 10.0;
    config.sqp.tick_time_limit_s = 10.0;
    let hover = quad.hover_input();
    let mut nmpc = Nmpc::new(
        QuadNmpcModel::new(quad.clone(), 0.01),
        config,
        Quadrotor::hover_state(&Vector3::zeros()),
        hover,
    )
    .unwrap();
    let mut states = vec![State::zeros(); 41];
    let inputs = vec![hover; 40];
    let mut x = Quadrotor::hover_state(&Vector3::new(0.5, -0.3, 0.2));
    let mut tick = |k: usize, x: &State, states: &mut Vec<State>| {
        for (j, s) in states.iter_mut().enumerate() {
            *s = reference_state(
                &Vector3::new(0.01 * (k + j) as f64, 0.0, 0.0),
                &Vector3::new(1.0, 0.0, 0.0),
            );
        }
        nmpc.tick(
            x,
            &Reference {
                states,
                inputs: &inputs,
            },
        )
        .unwrap()
    };
    // The cold tick may warm caches; count from the second on.
    let out = tick(0, &x, &mut states);
    x = quad.step(&x, &out.input, 0.01).unwrap();
    let before = allocations();
    for k in 1..50 {
        let out = tick(k, &x, &mut states);
        x = quad.step(&x, &out.input, 0.01).unwrap();
    }
    allocations() - before
}
