//! The scenarios the benchmarks and the NMPC example replay: the paper's
//! reference tracking on the plant, and a recorded simulated landing.

use landing::control::{QuadNmpcModel, paper_nmpc_config, reference_state};
use landing::{LanderError, LanderInput};
use nalgebra::Vector3;
use nmpc::{Backend, Condensing, Nmpc, NmpcConfig, Reference, TickOutput};
use quad_model::{Input, Plant, PlantConfig, QuadParams, Quadrotor, State};

/// Controller sample time of the paper, s.
pub const TS: f64 = 0.01;
/// Ticks in the tracking scenario: its first 4 s.
pub const TRACKING_TICKS: usize = 400;

/// The paper's controller for the tracking scenario: rotor thrusts in
/// [0.5, 11.5] N (the paper preset), paper weights.
pub fn tracking_controller(
    horizon: usize,
    backend: Backend,
    condensing: Condensing,
) -> Result<Nmpc<QuadNmpcModel, 13, 12, 4, 4, 0>, LanderError> {
    let quad = Quadrotor::new(QuadParams::paper())?;
    let mut config: NmpcConfig<12, 4, 4, 0> = paper_nmpc_config(&quad, horizon, condensing);
    config.backend = backend;
    let hover = quad.hover_input();
    Ok(Nmpc::new(
        QuadNmpcModel::new(quad, TS),
        config,
        Quadrotor::hover_state(&Vector3::zeros()),
        hover,
    )?)
}

/// The tracking scenario's references at tick `k`: the reference moves
/// along +x at 0.5 m/s from (2, 0, -1), level, with hover inputs.
pub fn tracking_reference(
    k: usize,
    horizon: usize,
    states: &mut [State],
    inputs: &mut [Input],
    hover: Input,
) {
    for (j, s) in states.iter_mut().enumerate().take(horizon + 1) {
        let t = (k + j) as f64 * TS;
        *s = reference_state(
            &Vector3::new(2.0 + 0.5 * t, 0.0, -1.0),
            &Vector3::new(0.5, 0.0, 0.0),
        );
    }
    inputs.iter_mut().for_each(|u| *u = hover);
}

/// What one tick of [`fly_tracking`] saw.
pub struct TrackingTick<'a> {
    /// Tick index.
    pub k: usize,
    /// The state the controller was given.
    pub state: &'a State,
    /// The references it tracked.
    pub references: &'a [State],
    /// Its output.
    pub output: &'a TickOutput<4>,
    /// Wall-clock time of the tick, s.
    pub elapsed_s: f64,
}

/// Flies the tracking scenario's first 4 s in closed loop on the plant (the
/// vehicle starts hovering at the origin), calling `on_tick` after each tick.
/// A tick without a plan is the warm-up ([`Nmpc::warm_up`], the cold solve
/// without a deadline), as a flight runs it before the controller acts.
pub fn fly_tracking(
    nmpc: &mut Nmpc<QuadNmpcModel, 13, 12, 4, 4, 0>,
    mut on_tick: impl FnMut(TrackingTick<'_>),
) -> Result<(), LanderError> {
    let horizon = nmpc.config().horizon;
    let quad = nmpc.model().quad.clone();
    let hover = quad.hover_input();
    let mut plant = Plant::new(
        quad.clone(),
        Quadrotor::hover_state(&Vector3::zeros()),
        PlantConfig::default(),
    )?;
    let mut states = vec![State::zeros(); horizon + 1];
    let mut inputs = vec![hover; horizon];
    for k in 0..TRACKING_TICKS {
        tracking_reference(k, horizon, &mut states, &mut inputs, hover);
        let state = *plant.state();
        let start = std::time::Instant::now();
        let reference = Reference {
            states: &states,
            inputs: &inputs,
        };
        let output = if nmpc.is_warm() {
            nmpc.tick(&state, &reference)?
        } else {
            nmpc.warm_up(&state, &reference)?
        };
        let elapsed_s = start.elapsed().as_secs_f64();
        plant.step(&quad.allocation().saturate(&output.input).thrusts_n, TS)?;
        on_tick(TrackingTick {
            k,
            state: &state,
            references: &states,
            output: &output,
            elapsed_s,
        });
    }
    Ok(())
}

/// The state measured at every tick of [`fly_tracking`], so a benchmark can
/// replay exactly the QPs a controller meets.
pub fn record_tracking_run(
    horizon: usize,
    backend: Backend,
    condensing: Condensing,
) -> Result<Vec<State>, LanderError> {
    let mut nmpc = tracking_controller(horizon, backend, condensing)?;
    let mut out = Vec::with_capacity(TRACKING_TICKS);
    fly_tracking(&mut nmpc, |t| out.push(*t.state))?;
    Ok(out)
}

/// The measurements a lander with the default configuration received over
/// the paper's simulated landing (seed `seed`), tick by tick, to replay.
pub fn record_landing_inputs(seed: u64) -> Result<Vec<LanderInput>, LanderError> {
    let flight = crate::Simulation::new(
        landing::LanderConfig::default(),
        crate::Scenario::paper_like(seed),
    )?
    .run()?;
    Ok(flight.log.iter().map(|row| row.input).collect())
}
