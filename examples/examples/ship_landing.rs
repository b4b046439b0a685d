//! A landing on a ship's deck: one trial of `ScenarioRanges::deck` (a ship
//! under way whose deck heaves, pitches and rolls), flown with
//! `LanderConfig::ship()` (the deck's heave predicted, the touchdown
//! time chosen).
//!
//! Prints the phase timeline and the touchdown judged in the deck's frame,
//! and draws into `out/ship_landing/`: the deck's height under the pad
//! against the vehicle's skids and the estimate of the pad's height
//! (`heave.svg`), the speed of the skids relative to the deck along its
//! normal through the flight (`normal_speed.svg`), and the touchdown point
//! on the pad (`touchdown.svg`).
//!
//! Run: `cargo run --release --example ship_landing [-- --seed N]`

use std::path::Path;

use clap::Parser;
use examples::svg::{Chart, Series, by_phase};
use landing::LanderConfig;
use landing_sim::trial::{TrialSpec, describe};
use landing_sim::{LogRow, SimResult, Simulation};
use nalgebra::Vector3;

const OUT: &str = "out/ship_landing";

/// A landing on a ship's deck.
#[derive(Debug, Parser)]
struct Args {
    /// The trial's seed (as `monte_carlo --scenario deck`'s).
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let spec = TrialSpec {
        deck: true,
        no_deadline: true,
        ..TrialSpec::default()
    };
    let (scenario, _) = spec.scenario(args.seed);
    let config = spec.config(LanderConfig::ship(), &scenario);
    println!("Ship landing, seed {}: {}", args.seed, describe(&scenario));
    let (gear, half) = (scenario.gear_height_m, scenario.pad_half_size_m);
    let r = Simulation::new(config, scenario)?.run()?;
    println!("\nphase timeline");
    for (t, p) in &r.phases {
        println!("  {t:6.2} s  {p:?}");
    }
    match r.contact {
        Some(c) => println!(
            "\ncontact at {:.2} s: {} the pad, {:.3} m from its centre, \
             {:+.3} m/s along the deck's normal, {:.3} m/s relative, {:.1} deg against the normal",
            c.time_s,
            if c.on_pad { "on" } else { "off" },
            c.distance_m,
            c.normal_speed_mps,
            c.relative_velocity_mps.norm(),
            c.tilt_rad.to_degrees()
        ),
        None => println!("\nno contact"),
    }
    let dir = Path::new(OUT);
    std::fs::create_dir_all(dir)?;
    heave(&r, gear, dir)?;
    normal_speed(&r, gear, dir)?;
    touchdown(&r, half, dir)?;
    println!("wrote {OUT}/heave.svg, normal_speed.svg, touchdown.svg");
    Ok(())
}

/// The skids' point under the vehicle's centre of mass, ENU, m.
fn skid(row: &LogRow, gear_m: f64) -> Vector3<f64> {
    row.vehicle.fixed_rows::<3>(0).into_owned() - Vector3::z() * gear_m
}

/// The deck's height under the pad, the skids' (by phase) and the
/// estimated pad height, against time.
fn heave(r: &SimResult, gear_m: f64, dir: &Path) -> std::io::Result<()> {
    let mut c = Chart::new("Deck heave and vehicle height", "time [s]", "height [m]");
    let deck = r
        .log
        .iter()
        .map(|x| (x.time_s, x.platform.position_m.z))
        .collect();
    c.series.push(Series::line("pad (true)", "seagreen", deck));
    let est = r
        .log
        .iter()
        .map(|x| (x.time_s, x.output.telemetry.platform.position_m.z))
        .collect();
    c.series.push(Series::line("pad (estimate)", "olive", est));
    c.series
        .extend(by_phase(r, "skids", |x| (x.time_s, skid(x, gear_m).z)));
    c.save(dir.join("heave.svg"))
}

/// The skids' speed relative to the deck's surface under them, along its
/// normal (negative: closing), against time.
fn normal_speed(r: &SimResult, gear_m: f64, dir: &Path) -> std::io::Result<()> {
    let mut c = Chart::new(
        "Skids' speed along the deck's normal (negative: closing)",
        "time [s]",
        "relative normal speed [m/s]",
    );
    c.series.extend(by_phase(r, "skids", |x| {
        let s = skid(x, gear_m);
        let v = x.vehicle.fixed_rows::<3>(7).into_owned();
        (
            x.time_s,
            (v - x.platform.velocity_at(&s)).dot(&x.platform.normal()),
        )
    }));
    c.save(dir.join("normal_speed.svg"))
}

/// The pad's square and the touchdown point in its frame.
fn touchdown(r: &SimResult, half_m: f64, dir: &Path) -> std::io::Result<()> {
    let mut c = Chart::new("Touchdown on the pad (pad frame)", "pad x [m]", "pad y [m]");
    c.equal_axes = true;
    let square = [
        (-1.0, -1.0),
        (1.0, -1.0),
        (1.0, 1.0),
        (-1.0, 1.0),
        (-1.0, -1.0),
    ];
    let edge = square
        .iter()
        .map(|(x, y)| (x * half_m, y * half_m))
        .collect();
    c.series.push(Series::line("pad edge", "gray", edge));
    let points = r
        .contacts
        .iter()
        .map(|c| (c.offset_on_pad_m.x, c.offset_on_pad_m.y))
        .collect();
    c.series
        .push(Series::scatter("contacts", "crimson", points));
    c.save(dir.join("touchdown.svg"))
}
