//! Closed loop on the quadrotor: the paper's NMPC (N = 80, Ts = 0.01 s)
//! flies the simulation plant (motor lag included) from a 1 m offset to
//! hover, with the rotor
//! thrusts inside their limits at every tick.

use landing::control::{QuadNmpcModel, paper_nmpc_config, reference_state};
use nalgebra::Vector3;
use nmpc::{Condensing, Nmpc, Reference, TickStatus};
use quad_model::{Plant, PlantConfig, QuadParams, Quadrotor, VEL};

#[test]
fn nmpc_recovers_hover_from_a_one_metre_offset() {
    let quad = Quadrotor::new(QuadParams::paper()).unwrap();
    let mut config = paper_nmpc_config(&quad, 80, Condensing::Partial(4));
    // Tests are not optimised to release level: no real-time deadline here.
    config.solver.time_limit_s = 1.0;
    config.sqp.tick_time_limit_s = 1.0;
    let hover = quad.hover_input();
    let level = Quadrotor::hover_state(&Vector3::new(0.0, 0.0, 1.0));
    let mut nmpc = Nmpc::new(QuadNmpcModel::new(quad.clone(), 0.01), config, level, hover).unwrap();
    let target = Vector3::new(0.0, 0.0, 1.0);
    let states = vec![reference_state(&target, &Vector3::zeros()); 81];
    let inputs = vec![hover; 80];
    let start = Quadrotor::hover_state(&Vector3::new(1.0, 0.0, 1.0));
    let mut plant = Plant::new(quad.clone(), start, PlantConfig::default()).unwrap();
    let (lo, hi) = quad.allocation().rotor_thrust_limits_n();
    for tick in 0..800 {
        let out = nmpc
            .tick(
                plant.state(),
                &Reference {
                    states: &states,
                    inputs: &inputs,
                },
            )
            .unwrap();
        assert!(
            matches!(
                out.status,
                TickStatus::Solved | TickStatus::SolvedInaccurate
            ),
            "tick {tick}: {:?}",
            out.status
        );
        let thrusts = quad.allocation().thrusts(&out.input);
        // Interior-point solutions sit inside the limits up to the tolerance.
        assert!(
            thrusts.iter().all(|&t| t >= lo - 1e-5 && t <= hi + 1e-5),
            "tick {tick}: {thrusts:?}"
        );
        plant.step(&thrusts, 0.01).unwrap();
    }
    let s = plant.state();
    let err = (s.fixed_rows::<3>(0) - target).norm();
    let speed = s.fixed_rows::<3>(VEL).norm();
    // The paper's weights over a 0.8 s horizon give a damped oscillation of
    // ~2 s period (measured: 5 cm overshoot, 3 cm at 3.5 s, 0.5 mm at 7.5 s,
    // with or without the plant's motor lag). After 8 s: within 5 mm, at rest.
    assert!(err < 0.005, "position error {err} m after 8 s");
    assert!(speed < 0.005, "speed {speed} m/s after 8 s");
}
