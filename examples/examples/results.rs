//! Writes `docs/results.md`, and the short table between the
//! `<!-- results -->` markers of the root README, from the Monte Carlo
//! campaigns' JSON reports: the full range (200 trials) through PX4's
//! default rate loop, again with rotor thrusts and again on RTK GNSS
//! (`--sensors gnss`), the paper's conditions
//! (200) and the fault campaign (500), each flown without the wall-clock
//! deadline so that the figures are the same on any machine.
//!
//! Run: `cargo run --release --example results` (flies the campaigns, writes
//! their reports to `out/results/`, then the documents), or
//! `cargo run --release --example results -- --from DIR` to write the
//! documents from reports already in DIR (`full.json`, `full_thrusts.json`,
//! `gnss.json`, `paper.json`, `faults.json`, as `monte_carlo --json` writes
//! them).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Parser;
use examples::campaign::{Campaign, Drive, Report, TrialSpec, num};
use landing_sim::SensorSuite;

/// The campaigns: file stem, title, and what flies it (without the
/// deadline, so that the outcomes are the same on any machine).
const CAMPAIGNS: [(&str, &str, Campaign); 5] = [
    (
        "full",
        "Full range, through a rate loop",
        campaign(200, false, false, None, SensorSuite::Mocap),
    ),
    (
        "full_thrusts",
        "Full range, rotor thrusts",
        campaign(
            200,
            false,
            false,
            Some(Drive::RotorThrusts),
            SensorSuite::Mocap,
        ),
    ),
    (
        "gnss",
        "Full range, RTK GNSS on both",
        campaign(200, false, false, None, SensorSuite::Gnss),
    ),
    (
        "paper",
        "The paper's conditions",
        campaign(200, true, false, None, SensorSuite::Mocap),
    ),
    (
        "faults",
        "Faults",
        campaign(500, false, true, None, SensorSuite::Mocap),
    ),
];

const fn campaign(
    trials: usize,
    paper: bool,
    faults: bool,
    actuation: Option<Drive>,
    sensors: SensorSuite,
) -> Campaign {
    Campaign {
        trials,
        seed: 1,
        trial: TrialSpec {
            paper,
            deck: false,
            faults,
            platform_velocity_sigma_mps: None,
            platform_attitude_sigma_rad: None,
            no_deadline: true,
            qp_time_limit_s: None,
            actuation,
            nominal_vehicle: false,
            sensors,
        },
    }
}
const README_BEGIN: &str =
    "<!-- results:begin (written by `cargo run --release --example results`) -->";
const README_END: &str = "<!-- results:end -->";

/// Write the results documents from the campaigns' reports.
#[derive(Debug, Parser)]
struct Args {
    /// Read the reports from this directory instead of flying the campaigns.
    #[arg(long, value_name = "DIR")]
    from: Option<PathBuf>,
    /// Where the documents go (the workspace root).
    #[arg(long, value_name = "DIR", default_value = ".")]
    root: PathBuf,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let reports = match &args.from {
        Some(dir) => read(dir)?,
        None => fly(Path::new("out/results"))?,
    };
    for ((stem, title, _), r) in CAMPAIGNS.iter().zip(&reports) {
        let path = args.root.join(format!("docs/touchdowns_{stem}.svg"));
        examples::campaign::touchdown_chart(&r.records, &title.to_lowercase()).save(&path)?;
        println!("wrote {}", path.display());
    }
    let results = args.root.join("docs/results.md");
    std::fs::write(&results, document(&reports))?;
    println!("wrote {}", results.display());
    let readme = args.root.join("README.md");
    let text = std::fs::read_to_string(&readme)?;
    std::fs::write(&readme, with_summary(&text, &reports)?)?;
    println!("wrote the summary table of {}", readme.display());
    Ok(())
}

/// Flies every campaign without a deadline, keeping each report in `dir`.
fn fly(dir: &Path) -> Result<Vec<Report>, Box<dyn std::error::Error>> {
    std::fs::create_dir_all(dir)?;
    let mut reports = Vec::new();
    for (stem, title, c) in CAMPAIGNS {
        eprintln!("{title}");
        let report = Report::of(examples::campaign::fly(&c));
        std::fs::write(
            dir.join(format!("{stem}.json")),
            serde_json::to_string_pretty(&report)?,
        )?;
        reports.push(report);
    }
    Ok(reports)
}

fn read(dir: &Path) -> Result<Vec<Report>, Box<dyn std::error::Error>> {
    CAMPAIGNS
        .iter()
        .map(|(stem, ..)| {
            let path = dir.join(format!("{stem}.json"));
            let text =
                std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            Ok(serde_json::from_str(&text)?)
        })
        .collect()
}

/// The README's table: one row per campaign.
fn summary(reports: &[Report]) -> String {
    let mut s = String::from(
        "| campaign | landed | unsafe | touchdown error, mean / max | contact speed, max | NMPC tick, median / p99 |\n|---|---|---|---|---|---|\n",
    );
    for ((_, title, _), r) in CAMPAIGNS.iter().zip(reports) {
        let _ = writeln!(
            s,
            "| {title} ({} trials) | {:.1} % | {} | {} / {} m | {} m/s | {} / {} ms |",
            r.trials,
            100.0 * r.success_rate,
            r.unsafe_,
            num(r.touchdown_error_m.mean, 3),
            num(r.touchdown_error_m.max, 3),
            num(r.touchdown_rel_speed_mps.max, 2),
            num(r.nmpc_solve_ms.median, 2),
            num(r.nmpc_solve_ms.p99, 2),
        );
    }
    s
}

fn with_summary(readme: &str, reports: &[Report]) -> Result<String, String> {
    let (Some(a), Some(b)) = (readme.find(README_BEGIN), readme.find(README_END)) else {
        return Err(format!(
            "README.md lacks the markers {README_BEGIN} ... {README_END}"
        ));
    };
    let a = a + README_BEGIN.len();
    Ok(format!(
        "{}\n{}{}",
        &readme[..a],
        summary(reports),
        &readme[b..]
    ))
}

fn document(reports: &[Report]) -> String {
    let mut s = String::from(
        "# Results\n\nWritten by `cargo run --release --example results` from the Monte Carlo\n\
         campaigns' JSON reports; do not edit by hand. Every trial flies\n\
         `LanderConfig::robust()` in `landing-sim`, told its sensor latency, without\n\
         the NMPC's wall-clock deadline (`--no-deadline`), so that the outcomes are\n\
         the same on any machine. The NMPC tick times are wall-clock times on the\n\
         machine that flew them, one trial per core at once, under whatever else\n\
         it ran: the criterion benchmarks measure speed.\n\n",
    );
    s += "A trial succeeds when the vehicle comes down on the pad under 1 m/s relative\n\
          and 10 degrees of tilt and ends landed. With faults a trial is landed,\n\
          aborted safely, or unsafe: any contact off the pad, over 0.5 m/s vertically\n\
          or over 30 degrees.\n\n";
    s += &summary(reports);
    for (campaign, r) in CAMPAIGNS.iter().zip(reports) {
        section(&mut s, *campaign, r);
    }
    s
}

fn section(s: &mut String, (stem, title, c): (&str, &str, Campaign), r: &Report) {
    let flags = c.flags();
    let _ = write!(
        s,
        "\n## {title}\n\n`cargo run --release --example monte_carlo -- {flags}`\n\n\
         ![Touchdown points, {title}](touchdowns_{stem}.svg)\n\n"
    );
    s.push_str(&r.figure_table());
    let others: Vec<_> = r.records.iter().filter(|t| !t.landed()).collect();
    if others.is_empty() {
        return;
    }
    s.push_str("\n| seed | outcome | scenario | faults |\n|---|---|---|---|\n");
    for t in others {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            t.seed,
            t.outcome,
            t.scenario,
            t.faults.join(", ")
        );
    }
}
