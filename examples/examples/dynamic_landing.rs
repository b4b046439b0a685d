//! The paper's simulation: a quadrotor starting at (2, 2, 2) m lands on a
//! platform that starts at (4, 6, 0.1) m and drives the TurtleBot-like
//! motion, with N(0, 0.01 m^2) noise on both positions.
//!
//! Prints the phase timeline and the touchdown figures, and writes a CSV
//! log and SVG plots to `out/dynamic_landing/`. The lander runs
//! `LanderConfig::robust()` (constant-acceleration platform model,
//! disturbance estimation); `--paper` runs the paper's filter instead
//! (`LanderConfig::default()`: constant velocity, 18-dimensional).
//!
//! Run: `cargo run --release --example dynamic_landing [-- --seed N] [--paper]`
//!
//! `--seeds N` flies seeds 1 to N instead and prints one line per landing
//! and a summary (no plots).

use std::fmt::Write as _;
use std::path::Path;

use clap::Parser;
use examples::stats::{max, mean, quantile};
use examples::svg::{Chart, Series, by_phase};
use landing::{LanderConfig, Phase};
use landing_sim::{LogRow, Scenario, SimResult, Simulation};
use quad_model::Quadrotor;

const OUT: &str = "out/dynamic_landing";

/// The paper's simulated landing.
#[derive(Debug, Parser)]
struct Args {
    /// The flight's seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Fly the paper's filter (`LanderConfig::default()`) instead of `robust()`.
    #[arg(long)]
    paper: bool,
    /// Fly seeds 1 to N and print one line per landing (no plots).
    #[arg(long, value_name = "N")]
    seeds: Option<u64>,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let (seed, paper) = (args.seed, args.paper);
    let config = if paper {
        LanderConfig::default()
    } else {
        LanderConfig::robust()
    };
    if let Some(n) = args.seeds {
        return many(n, &config);
    }
    let quad = Quadrotor::new(config.vehicle.clone())?;
    let scenario = Scenario::paper_like(seed);
    println!(
        "Dynamic landing (paper scenario, seed {seed}): vehicle from {:?}, platform from {:?}, {} motion",
        scenario.vehicle_start_m.as_slice(),
        scenario.platform_start_m.as_slice(),
        scenario.platform.name(),
    );
    println!(
        "controller: {} ({}-dimensional joint filter)",
        if paper {
            "LanderConfig::default(), the paper's"
        } else {
            "LanderConfig::robust()"
        },
        landing::Lander::new(config.clone())?
            .estimator()
            .tangent_dim(),
    );
    let result = Simulation::new(config, scenario)?.run()?;
    print_timeline(&result);
    print_touchdown(&result);
    print_solver(&result);
    let dir = Path::new(OUT);
    std::fs::create_dir_all(dir)?;
    write_csv(&result, &dir.join("log.csv"))?;
    plot(&result, &quad, dir)?;
    println!("wrote {OUT}/log.csv and {OUT}/*.svg");
    if !result.landed_on_pad() {
        return Err("the vehicle did not land on the pad".into());
    }
    Ok(())
}

/// Flies seeds 1..=n and prints the touchdown figures of each and their summary.
fn many(n: u64, config: &LanderConfig) -> Result<(), Box<dyn std::error::Error>> {
    println!("seed  outcome       distance_m  rel_speed_mps  tilt_deg  time_error_s");
    let (mut d, mut v, mut dt, mut landed) = (Vec::new(), Vec::new(), Vec::new(), 0);
    for seed in 1..=n {
        let r = Simulation::new(config.clone(), Scenario::paper_like(seed))?.run()?;
        let outcome = if r.landed_on_pad() {
            "on the pad"
        } else {
            "MISSED"
        };
        landed += r.landed_on_pad() as usize;
        match (r.contact, r.prescribed_touchdown_s) {
            (Some(c), Some(t_f)) => {
                println!(
                    "{seed:4}  {outcome:12}  {:10.4}  {:13.3}  {:8.2}  {:+12.3}",
                    c.distance_m,
                    c.relative_velocity_mps.norm(),
                    c.tilt_rad.to_degrees(),
                    c.time_s - t_f
                );
                d.push(c.distance_m);
                v.push(c.relative_velocity_mps.norm());
                dt.push((c.time_s - t_f).abs());
            }
            _ => println!("{seed:4}  {outcome:12}  no touchdown"),
        }
    }
    println!(
        "\n{landed} of {n} on the pad; distance from centre mean {:.4} m, max {:.4} m; \
         relative speed mean {:.3} m/s, max {:.3} m/s; |time error| mean {:.3} s, max {:.3} s",
        mean(&d),
        max(&d),
        mean(&v),
        max(&v),
        mean(&dt),
        max(&dt)
    );
    if landed as u64 != n {
        return Err("not every flight landed on the pad".into());
    }
    Ok(())
}

fn print_timeline(r: &SimResult) {
    println!("\nphase timeline");
    for (t, p) in &r.phases {
        println!("  {t:6.2} s  {p:?}");
    }
    if let Some(reason) = r.log.last().and_then(|x| x.output.telemetry.last_abort) {
        println!("  last abort or hold reason: {reason:?}");
    }
}

fn print_touchdown(r: &SimResult) {
    println!("\ntouchdown");
    let Some(c) = r.contact else {
        println!("  no contact");
        return;
    };
    let v = c.relative_velocity_mps;
    println!("  on the pad:            {}", c.on_pad);
    println!(
        "  distance from centre:  {:.4} m (offset in the pad frame {:+.4}, {:+.4} m)",
        c.distance_m, c.offset_on_pad_m.x, c.offset_on_pad_m.y
    );
    println!(
        "  relative velocity:     ({:+.3}, {:+.3}, {:+.3}) m/s, speed {:.3} m/s",
        v.x,
        v.y,
        v.z,
        v.norm()
    );
    println!(
        "  tilt:                  {:.2} deg",
        c.tilt_rad.to_degrees()
    );
    println!("  motors off at contact: {}", c.motors_off);
    if let Some(t_f) = r.prescribed_touchdown_s {
        println!(
            "  time:                  {:.3} s, prescribed {t_f:.3} s ({:+.3} s)",
            c.time_s,
            c.time_s - t_f
        );
    }
}

fn print_solver(r: &SimResult) {
    let mut ms: Vec<f64> = r.solve_times_s().iter().map(|s| s * 1e3).collect();
    if ms.is_empty() {
        return;
    }
    ms.sort_by(f64::total_cmp);
    let q = |p: f64| quantile(&ms, p);
    println!(
        "\nNMPC tick time over {} ticks: median {:.3} ms, p99 {:.3} ms, max {:.3} ms",
        ms.len(),
        q(0.5),
        q(0.99),
        ms[ms.len() - 1]
    );
}

fn write_csv(r: &SimResult, path: &Path) -> std::io::Result<()> {
    let mut s = String::from(
        "t_s,phase,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,est_x_m,est_y_m,est_z_m,pad_x_m,pad_y_m,pad_z_m,pad_vx_mps,pad_vy_mps,\
         est_pad_x_m,est_pad_y_m,est_pad_z_m,est_pad_vx_mps,est_pad_vy_mps,est_pad_vz_mps,ref_x_m,ref_y_m,ref_z_m,\
         thrust_n,tau_x_nm,tau_y_nm,tau_z_nm,throttle,motors_off,solve_ms\n",
    );
    for row in &r.log {
        let t = &row.output.telemetry;
        let c = &row.output.command;
        let v = &row.vehicle;
        let _ = writeln!(
            s,
            "{:.3},{:?},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            row.time_s,
            row.output.phase,
            v[0],
            v[1],
            v[2],
            v[7],
            v[8],
            v[9],
            t.vehicle[0],
            t.vehicle[1],
            t.vehicle[2],
            row.platform.position_m.x,
            row.platform.position_m.y,
            row.platform.position_m.z,
            row.platform.velocity_mps.x,
            row.platform.velocity_mps.y,
            t.platform.position_m.x,
            t.platform.position_m.y,
            t.platform.position_m.z,
            t.platform.velocity_mps.x,
            t.platform.velocity_mps.y,
            t.platform.velocity_mps.z,
            t.reference_position_m.x,
            t.reference_position_m.y,
            t.reference_position_m.z,
            c.thrust_n,
            c.torque_nm.x,
            c.torque_nm.y,
            c.torque_nm.z,
            c.throttle,
            c.motors_off as u8,
            t.solver.solve_time_s * 1e3,
        );
    }
    std::fs::write(path, s)
}

fn plot(r: &SimResult, quad: &Quadrotor, dir: &Path) -> std::io::Result<()> {
    top_view(r, dir)?;
    side_view(r, dir)?;
    velocity(r, dir)?;
    limits(r, quad, dir)?;
    descent(r, dir)?;
    estimation_errors(r, dir)
}

/// The vehicle's path by phase over the platform's, from above.
fn top_view(r: &SimResult, dir: &Path) -> std::io::Result<()> {
    let pad = |f: fn(&LogRow) -> (f64, f64)| r.log.iter().map(f).collect::<Vec<_>>();
    let touch: Vec<(f64, f64)> = r
        .contact
        .map(|_| {
            let last = r
                .log
                .iter()
                .find(|x| matches!(x.output.phase, Phase::Touchdown))
                .or(r.log.last());
            last.map(|x| (x.vehicle[0], x.vehicle[1]))
                .into_iter()
                .collect()
        })
        .unwrap_or_default();

    let mut top = Chart::new(
        "Top view: vehicle (by phase) and platform",
        "east x [m]",
        "north y [m]",
    );
    top.equal_axes = true;
    top.series.push(Series::line(
        "platform (true)",
        "seagreen",
        pad(|x| (x.platform.position_m.x, x.platform.position_m.y)),
    ));
    top.series
        .extend(by_phase(r, "vehicle", |x| (x.vehicle[0], x.vehicle[1])));
    top.series
        .push(Series::scatter("touchdown", "black", touch));
    top.save(dir.join("top_view.svg"))?;
    Ok(())
}

/// Height over time: pad, reference, vehicle by phase.
fn side_view(r: &SimResult, dir: &Path) -> std::io::Result<()> {
    let pad = |f: fn(&LogRow) -> (f64, f64)| r.log.iter().map(f).collect::<Vec<_>>();
    let mut side = Chart::new("Side view: height over time", "time [s]", "z [m]");
    side.series.push(Series::line(
        "pad surface (true)",
        "seagreen",
        pad(|x| (x.time_s, x.platform.position_m.z)),
    ));
    side.series.push(Series::line(
        "reference",
        "goldenrod",
        pad(|x| (x.time_s, x.output.telemetry.reference_position_m.z)),
    ));
    side.series
        .extend(by_phase(r, "vehicle", |x| (x.time_s, x.vehicle[2])));
    side.save(dir.join("side_view.svg"))?;
    Ok(())
}

/// The vehicle's velocity and the platform's, estimated and true.
fn velocity(r: &SimResult, dir: &Path) -> std::io::Result<()> {
    let pad = |f: fn(&LogRow) -> (f64, f64)| r.log.iter().map(f).collect::<Vec<_>>();
    let mut vel = Chart::new(
        "Vehicle velocity and the platform's estimated velocity",
        "time [s]",
        "velocity [m/s]",
    );
    vel.series.push(Series::line(
        "vehicle vx",
        "steelblue",
        pad(|x| (x.time_s, x.vehicle[7])),
    ));
    vel.series.push(Series::line(
        "vehicle vy",
        "crimson",
        pad(|x| (x.time_s, x.vehicle[8])),
    ));
    vel.series.push(Series::line(
        "platform vx (est.)",
        "navy",
        pad(|x| (x.time_s, x.output.telemetry.platform.velocity_mps.x)),
    ));
    vel.series.push(Series::line(
        "platform vy (est.)",
        "darkred",
        pad(|x| (x.time_s, x.output.telemetry.platform.velocity_mps.y)),
    ));
    vel.series.push(Series::line(
        "platform vx (true)",
        "lightsteelblue",
        pad(|x| (x.time_s, x.platform.velocity_mps.x)),
    ));
    vel.series.push(Series::line(
        "platform vy (true)",
        "lightpink",
        pad(|x| (x.time_s, x.platform.velocity_mps.y)),
    ));
    vel.save(dir.join("velocity.svg"))?;
    Ok(())
}

/// Thrust and torques against their limits.
fn limits(r: &SimResult, quad: &Quadrotor, dir: &Path) -> std::io::Result<()> {
    let pad = |f: fn(&LogRow) -> (f64, f64)| r.log.iter().map(f).collect::<Vec<_>>();
    let (f_lo, f_hi) = quad.allocation().collective_thrust_range_n();
    let span = |v: f64| vec![(0.0, v), (r.log.last().map_or(1.0, |x| x.time_s), v)];
    let mut thrust = Chart::new("Collective thrust and its limits", "time [s]", "thrust [N]");
    thrust.series.push(Series::line(
        "thrust",
        "steelblue",
        pad(|x| (x.time_s, x.output.command.thrust_n)),
    ));
    thrust
        .series
        .push(Series::line("limits", "gray", span(f_hi)));
    thrust.series.push(Series::line("", "gray", span(f_lo)));
    thrust.save(dir.join("thrust.svg"))?;

    let hover = quad.hover_thrust_n();
    let tau_max = quad.allocation().torque_authority_nm(hover, 0);
    let mut torque = Chart::new(
        "Body torques and the roll authority at hover thrust",
        "time [s]",
        "torque [N m]",
    );
    torque.series.push(Series::line(
        "tau_x",
        "steelblue",
        pad(|x| (x.time_s, x.output.command.torque_nm.x)),
    ));
    torque.series.push(Series::line(
        "tau_y",
        "crimson",
        pad(|x| (x.time_s, x.output.command.torque_nm.y)),
    ));
    torque.series.push(Series::line(
        "tau_z",
        "seagreen",
        pad(|x| (x.time_s, x.output.command.torque_nm.z)),
    ));
    torque
        .series
        .push(Series::line("+- authority", "gray", span(tau_max)));
    torque.series.push(Series::line("", "gray", span(-tau_max)));
    torque.save(dir.join("torque.svg"))?;
    Ok(())
}

/// The descent's reference against the flown path, relative to the true pad.
fn descent(r: &SimResult, dir: &Path) -> std::io::Result<()> {
    // The descent: the reference the NMPC was given against the flown path,
    // relative to the true pad so the landing itself is visible.
    let descent: Vec<&LogRow> = r
        .log
        .iter()
        .filter(|x| x.output.phase == Phase::Descend)
        .collect();
    let rel =
        |f: &dyn Fn(&LogRow) -> f64| descent.iter().map(|x| (x.time_s, f(x))).collect::<Vec<_>>();
    let mut mjt = Chart::new(
        "Descent: MJT reference against the flown path (relative to the true pad)",
        "time [s]",
        "relative position [m]",
    );
    for (axis, name, (light, dark)) in [
        (0, "x", ("lightsteelblue", "steelblue")),
        (1, "y", ("lightpink", "crimson")),
        (2, "z", ("palegreen", "seagreen")),
    ] {
        mjt.series.push(Series::line(
            &format!("reference {name}"),
            light,
            rel(&|x| x.output.telemetry.reference_position_m[axis] - x.platform.position_m[axis]),
        ));
        mjt.series.push(Series::line(
            &format!("flown {name}"),
            dark,
            rel(&|x| x.vehicle[axis] - x.platform.position_m[axis]),
        ));
    }
    mjt.save(dir.join("descent.svg"))?;
    Ok(())
}

/// Estimation errors while the motors run.
fn estimation_errors(r: &SimResult, dir: &Path) -> std::io::Result<()> {
    let flying: Vec<&LogRow> = r
        .log
        .iter()
        .filter(|x| !x.output.command.motors_off)
        .collect();
    let err =
        |f: &dyn Fn(&LogRow) -> f64| flying.iter().map(|x| (x.time_s, f(x))).collect::<Vec<_>>();
    let mut est = Chart::new(
        "Estimation errors (estimate - truth)",
        "time [s]",
        "error [m], [m/s]",
    );
    est.series.push(Series::line(
        "vehicle position |e| [m]",
        "steelblue",
        err(&|x| {
            (x.output.telemetry.vehicle.fixed_rows::<3>(0) - x.vehicle.fixed_rows::<3>(0)).norm()
        }),
    ));
    est.series.push(Series::line(
        "platform position |e| [m]",
        "seagreen",
        err(&|x| (x.output.telemetry.platform.position_m - x.platform.position_m).norm()),
    ));
    est.series.push(Series::line(
        "platform velocity |e| [m/s]",
        "crimson",
        err(&|x| (x.output.telemetry.platform.velocity_mps - x.platform.velocity_mps).norm()),
    ));
    est.save(dir.join("estimation_errors.svg"))?;
    Ok(())
}
