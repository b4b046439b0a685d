//! The paper's simulation: land on a moving platform.
//!
//! Run: `cargo run --release --example dynamic_landing`

use landing::LanderConfig;
use landing::sim::{Scenario, Simulation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario = Scenario::paper_like(1);
    let result = Simulation::new(LanderConfig::default(), scenario)?.run()?;
    for (t, p) in &result.phases {
        println!("{t:7.2} s  {p:?}");
    }
    println!("final {:?}, contact {:?}, prescribed {:?}", result.final_phase, result.contact, result.prescribed_touchdown_s);
    let mut last = None;
    for r in &result.log {
        if r.output.telemetry.last_abort != last {
            last = r.output.telemetry.last_abort;
            println!("{:.2} abort {:?}", r.time_s, last);
        }
    }
    for r in result.log.iter().skip(700).take(200).step_by(10) {
        let o = &r.output;
        let t = &o.telemetry;
        let ev = t.vehicle.fixed_rows::<2>(0) - r.vehicle.fixed_rows::<2>(0);
        let ep = t.platform.position_m.xy() - r.platform.position_m.xy();
        let evp = t.platform.velocity_mps.xy() - r.platform.velocity_mps.xy();
        let trk = r.vehicle.fixed_rows::<2>(0) - t.reference_position_m.xy();
        let rel = r.vehicle.fixed_rows::<2>(0) - r.platform.position_m.xy();
        println!("{:6.2} {:?} est_veh_err=({:.3},{:.3}) est_pad_err=({:.3},{:.3}) pad_v_err=({:.3},{:.3}) track=({:.3},{:.3}) rel=({:.3},{:.3})",
          r.time_s, o.phase, ev[0], ev[1], ep[0], ep[1], evp[0], evp[1], trk[0], trk[1], rel[0], rel[1]);
    }
    for r in result.log.iter().step_by(50).take(0) {
        let o = &r.output;
        println!(
            "{:6.2} {:?} p=({:.2},{:.2},{:.2}) pad=({:.2},{:.2},{:.2}) est_pv=({:.2},{:.2}) true_pv=({:.2},{:.2}) f={:.1} {:?}",
            r.time_s, o.phase, r.vehicle[0], r.vehicle[1], r.vehicle[2],
            r.platform.position_m[0], r.platform.position_m[1], r.platform.position_m[2],
            o.telemetry.platform.velocity_mps[0], o.telemetry.platform.velocity_mps[1],
            r.platform.velocity_mps[0], r.platform.velocity_mps[1],
            o.command.thrust_n, o.telemetry.solver
        );
    }
    Ok(())
}
