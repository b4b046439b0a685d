use landing::LanderConfig;
use landing::sim::{PlatformMotion, Scenario, SensorSpec, Simulation};
use nalgebra::Vector3;
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let motion = match args.get(1).map(|s| s.as_str()) {
        Some("stat") => PlatformMotion::Stationary,
        Some("fast") => PlatformMotion::Line { speed_mps: 1.5, heading_rad: 0.5 },
        Some("circle") => PlatformMotion::Circle { radius_m: 2.0, speed_mps: 0.8 },
        Some("eight") => PlatformMotion::FigureEight { size_m: 4.0, period_s: 20.0 },
        Some("line") => PlatformMotion::Line {
            speed_mps: 0.5,
            heading_rad: 0.5,
        },
        _ => PlatformMotion::turtle(0.26),
    };
    let sigma: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(0.1);
    let mut sc = Scenario::with_motion(1, motion);
    sc.vehicle_position = SensorSpec::gaussian(sigma.max(1e-4));
    sc.platform_position = SensorSpec::gaussian(sigma.max(1e-4));
    let mut cfg = LanderConfig::default();
    cfg.estimator.vehicle_position_sigma_m = sigma.max(1e-4);
    cfg.estimator.platform_position_sigma_m = sigma.max(1e-4);
    let env0 = |k: &str, d: f64| {
        std::env::var(k)
            .ok()
            .map(|v| v.parse().unwrap())
            .unwrap_or(d)
    };
    let vs = env0("VS", sigma.max(1e-4));
    let ps = env0("PS", sigma.max(1e-4));
    let asg = env0("AS", 0.01);
    sc.vehicle_position = SensorSpec::gaussian(vs);
    sc.platform_position = SensorSpec::gaussian(ps);
    sc.vehicle_attitude = SensorSpec::gaussian(asg);
    cfg.estimator.vehicle_position_sigma_m = vs;
    cfg.estimator.platform_position_sigma_m = ps;
    cfg.estimator.vehicle_attitude_sigma_rad = asg;
    let env = |k: &str, d: f64| {
        std::env::var(k)
            .ok()
            .map(|v| v.parse().unwrap())
            .unwrap_or(d)
    };
    cfg.estimator.vehicle_acceleration_sigma_mps2 = env("SA", 1.0);
    cfg.estimator.vehicle_angular_acceleration_sigma_radps2 = env("SW", 5.0);
    cfg.estimator.platform_manoeuvre_sigma = env("SP", 0.5);
    if std::env::var("CA").is_ok() {
        cfg.estimator.platform_model = landing::PlatformModel::ConstantAcceleration;
    }
    let quiet = std::env::var("Q").is_ok();
    cfg.input_weight[(0, 0)] = env("WF", 100.0);
    for i in 1..4 { cfg.input_weight[(i, i)] = env("WT", 100.0); }
    for i in 9..12 {
        cfg.state_weight[(i, i)] = env("WR", 400.0);
        cfg.terminal_weight[(i, i)] = env("WR", 400.0);
    }
    for i in 3..6 {
        cfg.state_weight[(i, i)] *= env("WA", 1.0);
        cfg.terminal_weight[(i, i)] *= env("WA", 1.0);
    }
    for i in 0..3 { cfg.state_weight[(i, i)] *= env("WP", 1.0); cfg.terminal_weight[(i, i)] *= env("WP", 1.0); }
    for i in 6..9 {
        cfg.state_weight[(i, i)] *= env("WV", 1.0);
        cfg.terminal_weight[(i, i)] *= env("WV", 1.0);
    }
    let mut dists = vec![];
    for seed in 0..(env("N", 1.0) as u64) {
        sc.seed = seed;
        let r = Simulation::new(cfg.clone(), sc.clone())?.run()?;
        dists.push(r.contact.map(|c| c.distance_m).unwrap_or(9.0));
        if quiet {
            let Some(row) = r
                .log
                .iter()
                .rev()
                .find(|x| x.output.phase == landing::Phase::Descend)
            else {
                println!(
                    "seed {seed} never descended: {:?} aborts {:?}",
                    r.phases,
                    r.log.last().map(|x| x.output.telemetry.last_abort)
                );
                continue;
            };
            let t = &row.output.telemetry;
            let ev = (t.vehicle.fixed_rows::<2>(0) - row.vehicle.fixed_rows::<2>(0)).norm();
            let ep = (t.platform.position_m.xy() - row.platform.position_m.xy()).norm();
            let trk = (row.vehicle.fixed_rows::<2>(0) - t.reference_position_m.xy()).norm();
            println!(
                "seed {seed} {:?} {:?} last-descend: veh_est {ev:.3} pad_est {ep:.3} track {trk:.3}",
                r.final_phase,
                r.contact.map(|c| (
                    c.distance_m,
                    c.relative_velocity_mps.norm(),
                    c.time_s - r.prescribed_touchdown_s.unwrap_or(0.0)
                ))
            );
        }
    }
    println!(
        "mean dist {:.4} max {:.4}",
        dists.iter().sum::<f64>() / dists.len() as f64,
        dists.iter().cloned().fold(0.0, f64::max)
    );
    if quiet {
        return Ok(());
    }
    sc.seed = env("SEED", 1.0) as u64;
    let result = Simulation::new(cfg, sc)?.run()?;
    for (t, p) in &result.phases {
        println!("{t:7.2} s  {p:?}");
    }
    println!("contact {:?}", result.contact);
    if std::env::var("DWELL").is_ok() {
        for r in result.log.iter().step_by(10) {
            let t = &r.output.telemetry;
            let ep = (t.vehicle.fixed_rows::<3>(0) - t.reference_position_m).norm();
            let ev = (t.vehicle.fixed_rows::<3>(7) - t.platform.velocity_mps).norm();
            println!("{:.2} {:?} ep {ep:.3} ev {ev:.3}", r.time_s, r.output.phase);
        }
    }
    let start = result
        .phases
        .iter()
        .find(|p| p.1 == landing::Phase::Descend)
        .map(|p| p.0)
        .unwrap_or(0.0);
    for r in result
        .log
        .iter()
        .filter(|r| r.time_s >= start - 0.5 && r.time_s <= start + 2.0)
        .step_by(5)
    {
        let o = &r.output;
        let t = &o.telemetry;
        let ev = t.vehicle.fixed_rows::<3>(0) - r.vehicle.fixed_rows::<3>(0);
        let trk = t.vehicle.fixed_rows::<3>(0) - t.reference_position_m;
        let rel = r.vehicle.fixed_rows::<3>(0) - r.platform.position_m;
        let _ = Vector3::<f64>::zeros();
        println!(
            "{:6.2} {:?} est_err=({:.3},{:.3},{:.3}) track=({:.3},{:.3},{:.3}) rel=({:.3},{:.3},{:.3}) v=({:.2},{:.2},{:.2})",
            r.time_s,
            o.phase,
            ev[0],
            ev[1],
            ev[2],
            trk[0],
            trk[1],
            trk[2],
            rel[0],
            rel[1],
            rel[2],
            r.vehicle[7],
            r.vehicle[8],
            r.vehicle[9]
        );
        println!(
            "        ref_v=({:.2},{:.2},{:.2}) est_v_err=({:.3},{:.3},{:.3}) status {:?} it {} f={:.1} tau=({:.3},{:.3})",
            t.reference_velocity_mps[0],
            t.reference_velocity_mps[1],
            t.reference_velocity_mps[2],
            t.vehicle[7] - r.vehicle[7],
            t.vehicle[8] - r.vehicle[8],
            t.vehicle[9] - r.vehicle[9],
            t.solver,
            t.qp_iterations,
            o.command.thrust_n,
            o.command.torque_nm[0],
            o.command.torque_nm[1]
        );
    }
    Ok(())
}
