//! Recover to hover from a tilted, tumbling start, flying the `quad-model`
//! plant (motor lag, rotor saturation, drag, a steady wind) with a simple
//! geometric controller, and draw the result to `out/hover_recovery.svg`.
//!
//! Run: `cargo run --release --example hover_recovery`

use examples::svg::{Chart, Series};
use nalgebra::{Vector3, Vector4};
use quad_model::{
    Disturbance, Input, Plant, PlantConfig, QUAT, QuadParams, Quadrotor, RATE, VEL, quat,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let params = QuadParams::x500();
    let quad = Quadrotor::new(params.clone())?;
    let mut start = Quadrotor::hover_state(&Vector3::new(0.0, 0.0, 1.0));
    start
        .fixed_rows_mut::<4>(QUAT)
        .copy_from(&quat::from_euler(0.5, -0.3, 0.8));
    start
        .fixed_rows_mut::<3>(RATE)
        .copy_from(&Vector3::new(2.0, -1.5, 1.0));
    let mut plant = Plant::new(quad.clone(), start, PlantConfig::default())?;
    plant.set_disturbance(Disturbance {
        wind_mps: Vector3::new(2.0, 0.0, 0.0),
        ..Default::default()
    })?;
    let target = Vector3::new(1.0, 1.0, 2.0);
    let dt = 0.01;
    let (mut pos, mut tilt, mut thrust) = (Vec::new(), Vec::new(), Vec::new());
    let mut saturated_ticks = 0;
    for k in 0..600 {
        let s = *plant.state();
        let u = geometric_control(&quad, &s, &target);
        let sat = quad.allocation().saturate(&u);
        saturated_ticks += sat.clipped as usize;
        plant.step(&sat.thrusts_n, dt)?;
        let t = k as f64 * dt;
        let p = plant.state().fixed_rows::<3>(0).into_owned();
        pos.push((t, (p - target).norm()));
        let q: Vector4<f64> = plant.state().fixed_rows::<4>(QUAT).into_owned();
        tilt.push((t, quat::tilt(&q).to_degrees()));
        thrust.push((t, sat.thrusts_n.max()));
    }
    let end = plant.state();
    let err = (end.fixed_rows::<3>(0) - target).norm();
    // The controller has no integral term: drag in the wind leaves D w / (m kp) = 0.0625 m.
    println!(
        "final position error {err:.4} m (no integral action: 0.0625 m expected from wind drag), speed {:.4} m/s",
        end.fixed_rows::<3>(VEL).norm()
    );
    println!("ticks with a saturated wrench: {saturated_ticks} of 600");
    let mut chart = Chart::new(
        "Hover recovery (X500 plant, 2 m/s wind)",
        "time [s]",
        "value",
    );
    chart
        .series
        .push(Series::line("position error [m]", "steelblue", pos));
    chart.series.push(Series::line(
        "tilt [deg / 10]",
        "darkorange",
        tilt.iter().map(|&(t, v)| (t, v / 10.0)).collect(),
    ));
    chart.series.push(Series::line(
        "max rotor thrust [N / 10]",
        "seagreen",
        thrust.iter().map(|&(t, v)| (t, v / 10.0)).collect(),
    ));
    chart.save("out/hover_recovery.svg")?;
    println!("wrote out/hover_recovery.svg");
    Ok(())
}

/// A textbook geometric controller (Lee, Leok, McClamroch 2010), tuned by hand
/// for the X500 preset: good enough to show the plant, not the project's controller.
fn geometric_control(quad: &Quadrotor, s: &quad_model::State, target: &Vector3<f64>) -> Input {
    let m = quad.params().mass_kg;
    let g = quad.params().gravity_mps2;
    let p = s.fixed_rows::<3>(0).into_owned();
    let v = s.fixed_rows::<3>(VEL).into_owned();
    let q: Vector4<f64> = s.fixed_rows::<4>(QUAT).into_owned();
    let w = s.fixed_rows::<3>(RATE).into_owned();
    let a_des = (target - p) * 4.0 - v * 3.0 + Vector3::new(0.0, 0.0, g);
    let r = quat::rotation_matrix(&q);
    let f_c = m * a_des.dot(&r.column(2));
    let b3 = a_des.normalize();
    let b1_ref = Vector3::x();
    let b2 = b3.cross(&b1_ref).normalize();
    let rd = nalgebra::Matrix3::from_columns(&[b2.cross(&b3), b2, b3]);
    let e = rd.transpose() * r - r.transpose() * rd;
    let e_r = Vector3::new(e[(2, 1)], e[(0, 2)], e[(1, 0)]) * 0.5;
    let j = quad.params().inertia_kgm2;
    let tau = j * (-e_r * 60.0 - w * 12.0) + w.cross(&(j * w));
    Input::new(f_c, tau[0], tau[1], tau[2])
}
