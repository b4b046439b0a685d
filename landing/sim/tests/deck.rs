//! A ship's deck in the simulator: a pad that heaves, pitches and rolls,
//! contact judged in its frame, and a vehicle that rides it once down.

use landing::{LanderConfig, Phase};
use landing_sim::{
    DeckMotion, PlatformMotion, PlatformState, Rng, Scenario, SeaState, Simulation, contact,
};
use nalgebra::Vector3;
use quad_model::quat;

/// A calm sea: 0.1 m of significant heave, a degree of pitch and roll,
/// the ship at 1 m/s; the pad 2 m aft of the centre of motion, whose
/// pitch adds heave of its own.
fn calm_deck() -> DeckMotion {
    let sea = SeaState {
        significant_heave_m: 0.1,
        heave_period_s: 8.0,
        significant_pitch_rad: 1f64.to_radians(),
        pitch_period_s: 7.0,
        significant_roll_rad: 1f64.to_radians(),
        roll_period_s: 9.0,
    };
    DeckMotion::draw(
        &sea,
        1.0,
        0.4,
        Vector3::new(-2.0, 0.0, 0.0),
        &mut Rng::new(9),
    )
}

fn deck_scenario(deck: DeckMotion) -> Scenario {
    let mut s = Scenario::with_motion(4, PlatformMotion::Deck(deck));
    s.platform_start_m = Vector3::new(4.0, 6.0, 1.0);
    s.vehicle_start_m = Vector3::new(2.0, 5.0, 3.0);
    s
}

fn config() -> LanderConfig {
    let mut c = LanderConfig::robust();
    c.solver_time_limit_s = 1.0;
    c.tick_time_limit_s = 1.0;
    c
}

#[test]
fn lands_on_a_calm_deck_and_rides_it() {
    let scenario = deck_scenario(calm_deck());
    let gear = scenario.gear_height_m;
    let r = Simulation::new(config(), scenario).unwrap().run().unwrap();
    let c = r
        .contact
        .unwrap_or_else(|| panic!("no contact: {:?}", r.phases));
    assert!(r.landed_on_pad(), "{c:?}, phases {:?}", r.phases);
    // A firm landing, judged against the deck: 1 m/s and 10 degrees.
    assert!(
        c.normal_speed_mps > -1.0 && c.normal_speed_mps <= 0.0,
        "{c:?}"
    );
    assert!(c.tilt_rad.to_degrees() < 10.0, "{c:?}");
    // Once landed the vehicle moves with the deck: its skids on the pad's
    // plane, its body tilted with it, its velocity the deck's under it.
    let landed: Vec<_> = r
        .log
        .iter()
        .filter(|row| row.output.phase == Phase::Landed)
        .collect();
    assert!(landed.len() > 50, "{} landed ticks", landed.len());
    let mut deck_tilt_deg: f64 = 0.0;
    for row in landed {
        let p = row.vehicle.fixed_rows::<3>(0).into_owned();
        let q = row.vehicle.fixed_rows::<4>(3).into_owned();
        let pad = row.platform;
        let n = pad.normal();
        assert!(
            ((p - pad.position_m).dot(&n) - gear).abs() < 1e-6,
            "t {}",
            row.time_s
        );
        assert!(quat::body_z(&q).dot(&n) > 1.0 - 1e-9, "t {}", row.time_s);
        let v = row.vehicle.fixed_rows::<3>(7).into_owned();
        assert!((v - pad.velocity_at(&p)).norm() < 1e-9, "t {}", row.time_s);
        deck_tilt_deg = deck_tilt_deg.max(n.z.acos().to_degrees());
    }
    // The deck did tilt under it.
    assert!(deck_tilt_deg > 0.3, "deck tilt {deck_tilt_deg} deg");
}

/// A deck that rises into a vehicle hovering over it is a contact, with
/// the deck's closing speed; the same deck sinking away is none; a deck
/// rolled under the skids is met where its tilted plane is.
#[test]
fn a_deck_rising_into_the_skids_is_a_contact() {
    let gear = 0.1;
    let hover = Vector3::new(0.1, 0.05, 1.0 + gear);
    let vehicle = quad_model::Quadrotor::hover_state(&hover);
    let deck = |vz: f64, roll: f64| {
        let mut pad = PlatformState::level(
            Vector3::new(0.0, 0.0, 1.0 + 1e-4),
            Vector3::new(0.0, 0.0, vz),
            Vector3::zeros(),
            0.0,
            0.0,
        );
        pad.attitude = quat::from_euler(roll, 0.0, 0.0);
        pad
    };
    let rising = contact(3.0, &vehicle, &deck(0.4, 0.0), gear, 0.25, false)
        .expect("the rising deck meets the skids");
    assert!(rising.on_pad);
    assert!((rising.normal_speed_mps + 0.4).abs() < 1e-12, "{rising:?}");
    assert!(contact(3.0, &vehicle, &deck(-0.4, 0.0), gear, 0.25, false).is_none());
    // Rolled 5 degrees: at 0.05 m to the left of the roll axis the deck's
    // plane is 4.4 mm higher than at its centre, so skids 1 mm above the
    // centre's level are in it, and the tilt is the deck's.
    let rolled = contact(
        3.0,
        &vehicle,
        &deck(0.0, 5f64.to_radians()),
        gear,
        0.25,
        false,
    )
    .expect("the rolled deck is above the skids");
    assert!(
        (rolled.tilt_rad.to_degrees() - 5.0).abs() < 1e-9,
        "{rolled:?}"
    );
    assert!(
        contact(
            3.0,
            &vehicle,
            &deck(0.0, -5f64.to_radians()),
            gear,
            0.25,
            false
        )
        .is_none()
    );
}
