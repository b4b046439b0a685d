//! PX4 offboard control over MAVLink 2: the `Lander` flies the simulator's
//! paper scenario, and each tick's command goes out as the
//! `SET_ATTITUDE_TARGET` PX4's offboard mode expects -- body rates in FRD,
//! collective thrust normalised by the lander's thrust map, attitude
//! ignored (type mask `ATTITUDE_IGNORE`) -- with a 1 Hz `HEARTBEAT` from
//! the companion computer. The stream never pauses: one setpoint per
//! control tick (100 Hz, far above PX4's 2 Hz offboard timeout), from the
//! first tick to the end of the flight.
//!
//! Run: `cargo run --release --example px4_offboard [-- --target HOST:PORT] [--fast] [--seed N]`
//!
//! `--target` defaults to `127.0.0.1:14580`, where PX4 SITL's onboard
//! (offboard API) link listens. The flight is paced to the wall clock;
//! `--fast` sends as fast as the lander computes (for tests). Every sent
//! setpoint is also written to `out/px4_offboard/setpoints.csv`, which
//! `examples/tests/check_px4_stream.py` compares with what an independent
//! MAVLink implementation (pymavlink) decodes from the wire.
//!
//! On a real vehicle the measurements would come from PX4
//! (`LOCAL_POSITION_NED`, `ATTITUDE_QUATERNION`, converted with
//! `landing::frames`) and from the platform's own link; here the simulator
//! provides them, and the plant flies the same command PX4 would.

use std::fmt::Write as _;
use std::time::{Duration, Instant};

use clap::Parser;
use landing::frames::attitude_target;
use landing::{LanderConfig, Phase};
use landing_sim::{LogRow, Scenario, Simulation};
use mavlink::dialects::common::{
    AttitudeTargetTypemask, HEARTBEAT_DATA, MavAutopilot, MavMessage, MavModeFlag, MavState,
    MavType, SET_ATTITUDE_TARGET_DATA,
};
use mavlink::{MavConnection, MavHeader, MavlinkVersion};

const OUT: &str = "out/px4_offboard";
/// The companion computer's identity: system 1 (the vehicle's), component
/// `MAV_COMP_ID_ONBOARD_COMPUTER`.
const SYSTEM_ID: u32 = 1;
const COMPONENT_ID: u8 = 191;
/// PX4's autopilot component on system 1.
const TARGET_SYSTEM: u8 = 1;
const TARGET_COMPONENT: u8 = 1;
/// Heartbeat period, s (MAVLink's 1 Hz convention).
const HEARTBEAT_PERIOD_S: f64 = 1.0;

/// The lander's commands as PX4 offboard setpoints over MAVLink 2.
#[derive(Debug, Parser)]
struct Args {
    /// Where to send, HOST:PORT (PX4 SITL's offboard link by default).
    #[arg(long, default_value = "127.0.0.1:14580")]
    target: String,
    /// The simulated flight's seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Send as fast as the lander computes, not paced to the wall clock.
    #[arg(long)]
    fast: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Args { target, seed, fast } = Args::parse();

    let mut link = mavlink::connect::<MavMessage>(&format!("udpout:{target}"))?;
    link.set_protocol_version(MavlinkVersion::V2);
    println!(
        "PX4 offboard bridge: SET_ATTITUDE_TARGET (rates FRD + thrust) at 100 Hz and HEARTBEAT at 1 Hz to udp://{target}{}",
        if fast {
            ", unpaced"
        } else {
            ", paced to the wall clock"
        }
    );

    let mut csv = String::from("time_boot_ms,sequence,roll_rate,pitch_rate,yaw_rate,thrust\n");
    let mut sequence: u8 = 0;
    let mut next_heartbeat_s = 0.0;
    let mut sent = 0usize;
    let mut failure: Option<mavlink::error::MessageWriteError> = None;
    let start = Instant::now();
    let sim = Simulation::new(LanderConfig::robust(), Scenario::paper_like(seed))?;
    let result = sim.run_with(|row: &LogRow| {
        if failure.is_some() {
            return;
        }
        let mut send = |msg: &MavMessage| {
            let header = MavHeader {
                system_id: SYSTEM_ID,
                component_id: COMPONENT_ID,
                sequence,
            };
            let s = sequence;
            sequence = sequence.wrapping_add(1);
            link.send(&header, msg).map(|_| s)
        };
        if row.time_s >= next_heartbeat_s {
            next_heartbeat_s += HEARTBEAT_PERIOD_S;
            if let Err(e) = send(&heartbeat()) {
                failure = Some(e);
                return;
            }
        }
        let (msg, sp) = setpoint(row);
        match send(&msg) {
            Ok(seq) => {
                sent += 1;
                let _ = writeln!(
                    csv,
                    "{},{seq},{:.9e},{:.9e},{:.9e},{:.9e}",
                    sp.time_boot_ms,
                    sp.body_roll_rate,
                    sp.body_pitch_rate,
                    sp.body_yaw_rate,
                    sp.thrust
                );
            }
            Err(e) => failure = Some(e),
        }
        if !fast {
            let due = Duration::from_secs_f64(row.time_s);
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
    })?;
    if let Some(e) = failure {
        return Err(format!("sending to {target} failed: {e}").into());
    }
    std::fs::create_dir_all(OUT)?;
    std::fs::write(format!("{OUT}/setpoints.csv"), csv)?;
    println!(
        "sent {sent} setpoints over {:.2} s of flight, final phase {:?}{}",
        result.log.last().map_or(0.0, |r| r.time_s),
        result.final_phase,
        if result.final_phase == Phase::Landed && result.landed_on_pad() {
            " (on the pad)"
        } else {
            ""
        }
    );
    println!("log: {OUT}/setpoints.csv");
    Ok(())
}

/// The heartbeat of a companion computer that is not an autopilot.
fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// One tick's command as PX4's rate setpoint. The attitude field carries
/// the measured attitude (NED / FRD) but is flagged ignored: PX4 flies
/// the body rates and thrust.
fn setpoint(row: &LogRow) -> (MavMessage, SET_ATTITUDE_TARGET_DATA) {
    let attitude = row
        .input
        .vehicle_attitude
        .unwrap_or_else(quad_model::quat::identity);
    let t = attitude_target(&row.output.command, &attitude);
    let data = SET_ATTITUDE_TARGET_DATA {
        time_boot_ms: (row.time_s * 1e3).round() as u32,
        q: t.attitude_ned_frd.map(|v| v as f32).into(),
        body_roll_rate: t.body_rate_frd_radps[0] as f32,
        body_pitch_rate: t.body_rate_frd_radps[1] as f32,
        body_yaw_rate: t.body_rate_frd_radps[2] as f32,
        thrust: t.thrust as f32,
        target_system: TARGET_SYSTEM,
        target_component: TARGET_COMPONENT,
        type_mask: AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE,
    };
    (MavMessage::SET_ATTITUDE_TARGET(data.clone()), data)
}
