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

/// RMS errors of the pad height predicted `ahead_s` (1 s and 2 s) over
/// the second minute of two, the pad's height sampled at 100 Hz under
/// `sigma_m` of noise: the deck predictor (`method`) and, for reference,
/// `LanderConfig::robust`'s platform estimate extrapolated (what the
/// lander has today), the fraction of the predictor's 1 s errors within
/// two of its sigmas, and the pad height's own standard deviation (the
/// error of predicting its mean). On the way it checks that an estimator
/// configured for a deck (`LanderConfig::ship`) predicts the platform's
/// height as the predictor does.
fn prediction_errors(deck: &DeckMotion, sigma_m: f64) -> ([f64; 2], [f64; 2], f64, f64) {
    use landing::estimator::{DeckPredictor, DeckPredictorConfig, Estimator};
    let start = Vector3::new(0.0, 0.0, 1.0);
    let truth = |t: f64| deck.state(&start, t);
    let mut config = DeckPredictorConfig::default();
    config.height_sigma_m = sigma_m;
    let mut predictor = DeckPredictor::new(&config, truth(0.0).position_m.z).unwrap();
    let quad = quad_model::Quadrotor::new(quad_model::QuadParams::paper()).unwrap();
    let mut ec = LanderConfig::robust().estimator;
    ec.platform_position_sigma_m = sigma_m;
    let hover = truth(0.0).position_m + Vector3::new(0.0, 0.0, 2.0);
    let mut estimator = Estimator::new(
        &quad,
        &ec,
        &hover,
        &quat::identity(),
        &truth(0.0).position_m,
    )
    .unwrap();
    let mut sc = LanderConfig::ship().estimator;
    sc.platform_position_sigma_m = sigma_m;
    sc.deck = Some(config);
    let mut ship = Estimator::new(
        &quad,
        &sc,
        &hover,
        &quat::identity(),
        &truth(0.0).position_m,
    )
    .unwrap();
    let mut rng = Rng::new(31);
    let (mut ours, mut held, mut within, mut n) = ([0.0; 2], [0.0; 2], 0.0, 0.0);
    let (mut sum, mut sum2) = (0.0, 0.0);
    for k in 1..=12_000 {
        let t = k as f64 * 0.01;
        let pad = truth(t).position_m;
        let z = pad + Vector3::from_fn(|_, _| sigma_m * rng.normal());
        predictor.predict(0.01).unwrap();
        predictor.update(z.z).unwrap();
        let vehicle = hover + Vector3::from_fn(|_, _| 0.01 * rng.normal());
        for e in [&mut estimator, &mut ship] {
            e.predict(&quad.hover_input(), 0.01).unwrap();
            e.update_vehicle_position(vehicle).unwrap();
            e.update_vehicle_attitude(&quat::identity()).unwrap();
            e.update_platform_position(z).unwrap();
        }
        if t > 60.0 && k % 10 == 0 {
            for (i, ahead) in [1.0, 2.0].into_iter().enumerate() {
                let real = truth(t + ahead).position_m.z;
                let p = predictor.ahead(ahead);
                let deck = ship.platform().predict(ahead);
                approx::assert_abs_diff_eq!(deck.position_m.z, p.height_m, epsilon = 1e-9);
                approx::assert_abs_diff_eq!(deck.velocity_mps.z, p.rate_mps, epsilon = 1e-9);
                ours[i] += (p.height_m - real).powi(2);
                held[i] += (estimator.platform().predict(ahead).position_m.z - real).powi(2);
                if i == 0 && (p.height_m - real).abs() <= 2.0 * p.sigma_m {
                    within += 1.0;
                }
            }
            sum += pad.z;
            sum2 += pad.z * pad.z;
            n += 1.0;
        }
    }
    let spread = (sum2 / n - (sum / n).powi(2)).max(0.0).sqrt();
    (
        ours.map(|e| (e / n).sqrt()),
        held.map(|e| (e / n).sqrt()),
        within / n,
        spread,
    )
}

#[test]
fn the_deck_predictor_sees_the_heave_coming() {
    // Three seaways, the pad 3 m aft (its pitch adds heave), under 5 cm of
    // noise. Extrapolating today's platform estimate is worse than
    // predicting the mean level (its acceleration swings with the waves).
    // The oscillators predict a second ahead within about half the
    // heave's spread on 8-11 s seas (a broad spectrum: two seconds ahead
    // they are no better than the mean), and their sigma covers the error.
    for (i, (heave, period, tilt_deg)) in [(0.2, 5.0, 1.0f64), (0.4, 8.0, 3.0), (0.6, 11.0, 5.0)]
        .into_iter()
        .enumerate()
    {
        let sea = SeaState {
            significant_heave_m: heave,
            heave_period_s: period,
            significant_pitch_rad: tilt_deg.to_radians(),
            pitch_period_s: period * 0.9,
            significant_roll_rad: tilt_deg.to_radians(),
            roll_period_s: period * 1.2,
        };
        let deck = DeckMotion::draw(
            &sea,
            3.0,
            0.0,
            Vector3::new(-3.0, 0.0, 0.0),
            &mut Rng::new(40 + i as u64),
        );
        let (ours, held, within, spread) = prediction_errors(&deck, 0.05);
        let what = format!(
            "heave {heave} m at {period} s: predicted {ours:.3?} m, extrapolated {held:.3?} m, \
             spread {spread:.3} m, within 2 sigma {within:.2}"
        );
        // Half today's error or less, a second and two ahead.
        assert!(ours[0] < 0.5 * held[0] && ours[1] < 0.5 * held[1], "{what}");
        // A second ahead, skill over the mean level where the heave is
        // slow enough to be seen coming; none on a 5 s chop.
        if period >= 8.0 {
            assert!(ours[0] < 0.65 * spread, "{what}");
        }
        assert!(within > 0.9, "{what}");
    }
}

/// A rougher sea: 0.4 m of significant heave at 7 s, 3 degrees of pitch
/// and roll, the ship at 3 m/s, the pad 3 m aft.
fn rough_deck(seed: u64) -> DeckMotion {
    let sea = SeaState {
        significant_heave_m: 0.4,
        heave_period_s: 7.0,
        significant_pitch_rad: 3f64.to_radians(),
        pitch_period_s: 6.0,
        significant_roll_rad: 3f64.to_radians(),
        roll_period_s: 9.0,
    };
    DeckMotion::draw(
        &sea,
        3.0,
        0.3,
        Vector3::new(-3.0, 0.0, 0.0),
        &mut Rng::new(seed),
    )
}

#[test]
fn the_ship_preset_meets_a_heaving_deck_softly() {
    // The deck's own heave over the flight is several times the contact
    // speed asked for: the descent meets it at its predicted height and
    // speed, and the vehicle waits over the heave's top, not the swell.
    let mut c = LanderConfig::ship();
    c.solver_time_limit_s = 1.0;
    c.tick_time_limit_s = 1.0;
    for seed in [3, 4] {
        let deck = rough_deck(seed);
        let heave_rate = (0..4000)
            .map(|k| {
                deck.state(&Vector3::zeros(), k as f64 * 0.01)
                    .velocity_mps
                    .z
                    .abs()
            })
            .fold(0.0, f64::max);
        let r = Simulation::new(c.clone(), deck_scenario(deck))
            .unwrap()
            .run()
            .unwrap();
        let contact = r
            .contact
            .unwrap_or_else(|| panic!("no contact: {:?}", r.phases));
        assert!(r.landed_on_pad(), "{contact:?}, phases {:?}", r.phases);
        assert!(
            heave_rate > 0.4,
            "the deck heaves at up to {heave_rate} m/s"
        );
        assert!(
            r.contacts.iter().all(|c| c.normal_speed_mps.abs() < 0.5),
            "{:?}",
            r.contacts
        );
    }
}

/// RMS errors of the deck's tilt predicted a second ahead over the second
/// minute of two, from its attitude alone and with its rates, each sampled
/// at 50 Hz under 0.005 rad (rad/s) of noise, and the tilt's spread about
/// its mean.
fn tilt_errors(deck: &DeckMotion) -> (f64, f64, f64) {
    use landing::estimator::{DeckPredictorConfig, DeckTilt};
    let start = Vector3::new(0.0, 0.0, 1.0);
    let tilt = |t: f64| {
        let s = deck.state(&start, t);
        quat::tilt(&s.attitude)
    };
    let c = DeckPredictorConfig::default();
    let (mut alone, mut with_rates) = (DeckTilt::new(&c).unwrap(), DeckTilt::new(&c).unwrap());
    let mut rng = Rng::new(7);
    let (mut e, mut er, mut sum, mut sum2, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for k in 0..6000 {
        let t = k as f64 * 0.02;
        let s = deck.state(&start, t);
        let q = quat::boxplus(&s.attitude, &Vector3::from_fn(|_, _| 0.005 * rng.normal()));
        let w = quat::rotation_matrix(&s.attitude).transpose() * s.angular_velocity_radps
            + Vector3::from_fn(|_, _| 0.005 * rng.normal());
        for d in [&mut alone, &mut with_rates] {
            d.predict(0.02).unwrap();
            d.update_attitude_at(&q, 0.0).unwrap();
        }
        with_rates.update_rates_at(&w, 0.0).unwrap();
        if t > 60.0 {
            let real = tilt(t + 1.0);
            e += (alone.ahead_rad(1.0) - real).powi(2);
            er += (with_rates.ahead_rad(1.0) - real).powi(2);
            sum += real;
            sum2 += real * real;
            n += 1.0;
        }
    }
    let spread = (sum2 / n - (sum / n).powi(2)).max(0.0).sqrt();
    ((e / n).sqrt(), (er / n).sqrt(), spread)
}

#[test]
fn the_deck_s_tilt_is_predicted_from_its_attitude_and_rates() {
    // Four seaways from a 5 s chop to an 11 s swell, 2 to 8 degrees of
    // roll (pitch six tenths of it), the ship heading north-east at 3 m/s.
    // The rates show the motion's phase: they cut the error a second
    // ahead on every sea, and on seas of 7 s and more the prediction has
    // skill over the mean tilt; on a 5 s chop none.
    for (i, (period, roll_deg)) in [(5.0, 2.0f64), (8.0, 4.0), (11.0, 8.0), (7.0, 6.0)]
        .into_iter()
        .enumerate()
    {
        let sea = SeaState {
            significant_heave_m: 0.3,
            heave_period_s: period,
            significant_pitch_rad: 0.6 * roll_deg.to_radians(),
            pitch_period_s: period * 0.9,
            significant_roll_rad: roll_deg.to_radians(),
            roll_period_s: period * 1.2,
        };
        let deck = DeckMotion::draw(
            &sea,
            3.0,
            0.5,
            Vector3::new(-3.0, 0.0, 0.0),
            &mut Rng::new(40 + i as u64),
        );
        let (alone, with_rates, spread) = tilt_errors(&deck);
        let what = format!(
            "{period} s, {roll_deg} deg: {alone:.4} rad alone, {with_rates:.4} with rates, \
             spread {spread:.4}"
        );
        eprintln!("{what}");
        assert!(with_rates < 0.8 * alone, "{what}");
        if period >= 7.0 {
            assert!(with_rates < 0.6 * spread, "{what}");
        }
    }
}
