//! Long run: ten simulated minutes of landing cycles -- hover, approach,
//! track, land, wait, take off, again -- on the moving platform, with the
//! estimator, planner and controller that fly each tick never rebuilt.
//! (That no tick allocates over such a cycle is `no_allocation`'s test.)

use landing::{AbortReason, LanderConfig, Phase};
use landing_sim::{PlatformMotion, Scenario, Simulation};
use nmpc::TickStatus;

/// Simulated time, s.
const DURATION_S: f64 = 600.0;
/// Time on the pad before each take-off, s.
const ON_PAD_S: f64 = 2.0;

#[test]
fn ten_minutes_of_landing_cycles() {
    let config = {
        let mut c = LanderConfig::robust();
        // Short horizon and a generous QP budget: what is tested here is
        // that nothing degrades over many cycles, not the real-time margin
        // (unoptimised test builds are several times slower).
        c.horizon = 30;
        c.solver_time_limit_s = 1.0;
        c.tick_time_limit_s = 1.0;
        c
    };
    let scenario = Scenario {
        max_time_s: DURATION_S,
        take_off_after_landed_s: Some(ON_PAD_S),
        ..Scenario::with_motion(
            5,
            PlatformMotion::Circle {
                radius_m: 3.0,
                speed_mps: 0.5,
            },
        )
    };
    let result = Simulation::new(config, scenario).unwrap().run().unwrap();

    let end = result.log.last().unwrap().time_s;
    assert!(
        end >= DURATION_S - 0.02,
        "the flight ended early at {end} s"
    );
    let entered = |phase: Phase| result.phases.iter().filter(|(_, p)| *p == phase).count();
    let (landings, take_offs) = (entered(Phase::Touchdown), entered(Phase::TakeOff));
    println!(
        "{landings} landings, {take_offs} take-offs, {} contacts in {end:.0} s",
        result.contacts.len()
    );
    // A cycle is about 9 s: dozens of them, each ending on the pad (a
    // landing's first contact may bounce once before the motors stop).
    assert!(landings >= 40, "only {landings} landings");
    assert!(take_offs + 1 >= landings && take_offs <= landings);
    for (i, c) in result.contacts.iter().enumerate() {
        assert!(
            c.on_pad && c.distance_m < 0.2,
            "contact {i} at {:.1} s: {c:?}",
            c.time_s
        );
    }
    // No solver failure, no estimator fault, in any cycle.
    let fallbacks = result
        .log
        .iter()
        .filter(|r| {
            matches!(
                r.output.telemetry.solver.status,
                Some(TickStatus::Fallback(_))
            )
        })
        .count();
    assert_eq!(fallbacks, 0, "NMPC fallbacks");
    let last = &result.log.last().unwrap().output.telemetry;
    assert_eq!(last.estimator_faults, 0);
    let go_arounds: Vec<_> = result
        .log
        .windows(2)
        .filter(|w| w[1].output.telemetry.go_arounds > w[0].output.telemetry.go_arounds)
        .map(|w| (w[1].time_s, w[1].output.telemetry.last_abort))
        .collect();
    println!("go-arounds: {go_arounds:?}");
    // A go-around is the lander refusing a landing it judges unsafe, not
    // a fault: allowed, rarely, and only because the vehicle drifted off
    // the pad's centre low down or the descent's replan left the limits
    // (two of the 46 descents here: measured).
    assert!(
        go_arounds.len() * 20 <= landings
            && go_arounds.iter().all(|(_, r)| {
                matches!(
                    r,
                    Some(AbortReason::NotOverPad | AbortReason::InfeasibleDescent)
                )
            }),
        "go-arounds: {go_arounds:?}"
    );
    // The estimate stays as certain as it was: the platform position sigma
    // in the last minute is within 50 % of the second minute's, and small.
    let sigma_over = |from: f64, to: f64| {
        result
            .log
            .iter()
            .filter(|r| (from..to).contains(&r.time_s))
            .map(|r| r.output.telemetry.platform_sigma.position_m.norm())
            .fold(0.0, f64::max)
    };
    let (early, late) = (
        sigma_over(60.0, 120.0),
        sigma_over(DURATION_S - 60.0, DURATION_S),
    );
    println!("platform position sigma, max: 60-120 s {early:.4} m, last minute {late:.4} m");
    assert!(late < 1.5 * early && late < 0.1, "{early} -> {late}");
    // And the vehicle estimate tracks the truth to the end.
    let worst = result
        .log
        .iter()
        .filter(|r| r.time_s > DURATION_S - 60.0)
        .map(|r| {
            (r.output.telemetry.vehicle.fixed_rows::<3>(0) - r.vehicle.fixed_rows::<3>(0)).norm()
        })
        .fold(0.0, f64::max);
    assert!(
        worst < 0.15,
        "vehicle position error {worst} m in the last minute"
    );
}
