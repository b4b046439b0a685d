//! The fixed-time landing planner and the shortest-feasible-duration search.

use nalgebra::Vector3;
#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};

use crate::feasibility::proven_feasible;
use crate::{BoundaryState, DeckProfile, MjtError, Sample, Trajectory, VehicleLimits};

/// Predicts the platform's state at an absolute time (s). Any closure
/// `Fn(f64) -> BoundaryState` is one.
pub trait PlatformPredictor {
    /// The platform's predicted position, velocity and acceleration at `t_s`.
    fn predict(&self, t_s: f64) -> BoundaryState;
}

impl<F: Fn(f64) -> BoundaryState> PlatformPredictor for F {
    fn predict(&self, t_s: f64) -> BoundaryState {
        self(t_s)
    }
}

/// Planner settings.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PlannerConfig {
    /// Vehicle reference point relative to the platform point at touchdown,
    /// m (ENU): e.g. the skid height above the pad. Default `(0, 0, 0)`.
    pub touchdown_offset_m: Vector3<f64>,
    /// Below this much remaining time the planner stops replanning and holds
    /// its last plan, s. Default 0.05 s (five 100 Hz ticks): replanning over
    /// a vanishing horizon divides by T^5 and turns estimate noise into
    /// unbounded acceleration.
    pub freeze_time_s: f64,
    /// End with the platform's acceleration (true, default) or with zero.
    pub match_acceleration: bool,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            touchdown_offset_m: Vector3::zeros(),
            freeze_time_s: 0.05,
            match_acceleration: true,
        }
    }
}

/// A trajectory and the absolute time (s) at which its clock starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Absolute time of the trajectory's `t = 0`, s.
    pub start_time_s: f64,
    /// The trajectory; it ends at the prescribed touchdown time.
    pub trajectory: Trajectory,
}

/// Replans a minimum-jerk descent every tick so that it ends on the
/// platform's predicted state at a fixed, absolute touchdown time.
///
/// ```
/// use mjt::{BoundaryState, FixedTimePlanner, PlannerConfig};
/// use nalgebra::Vector3;
///
/// // Touchdown at t = 1.5 s, the skids 0.1 m under the reference point.
/// let config = PlannerConfig {
///     touchdown_offset_m: Vector3::new(0.0, 0.0, 0.1),
///     freeze_time_s: 0.05,
///     match_acceleration: true,
/// };
/// let mut planner = FixedTimePlanner::new(config, 1.5)?;
/// // A pad driving along +x at 0.3 m/s, predicted by a closure.
/// let pad = |t: f64| BoundaryState::new(Vector3::new(0.3 * t, 0.0, 0.0), Vector3::new(0.3, 0.0, 0.0));
/// let vehicle = BoundaryState::new(Vector3::new(0.0, 0.0, 1.1), Vector3::new(0.3, 0.0, 0.0));
/// for k in 0..10 {
///     // Every tick, from where the vehicle is, to the same instant.
///     let now = 0.1 * k as f64;
///     planner.replan(now, &vehicle, &pad)?;
/// }
/// let end = planner.reference(1.5, &pad).unwrap();
/// assert!((end.position_m - Vector3::new(0.45, 0.0, 0.1)).norm() < 1e-9);
/// # Ok::<(), mjt::MjtError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct FixedTimePlanner {
    config: PlannerConfig,
    touchdown_time_s: f64,
    plan: Option<Plan>,
}

impl FixedTimePlanner {
    /// A planner for touchdown at absolute time `touchdown_time_s`.
    pub fn new(config: PlannerConfig, touchdown_time_s: f64) -> Result<Self, MjtError> {
        if !(config.freeze_time_s.is_finite() && config.freeze_time_s >= 0.0) {
            return Err(MjtError::InvalidDuration(config.freeze_time_s));
        }
        if !config.touchdown_offset_m.iter().all(|x| x.is_finite()) {
            return Err(MjtError::NonFinite("touchdown offset"));
        }
        if !touchdown_time_s.is_finite() {
            return Err(MjtError::NonFinite("touchdown time"));
        }
        Ok(Self {
            config,
            touchdown_time_s,
            plan: None,
        })
    }

    /// The prescribed touchdown time, s.
    pub fn touchdown_time_s(&self) -> f64 {
        self.touchdown_time_s
    }

    /// The current plan, if any.
    pub fn plan(&self) -> Option<&Plan> {
        self.plan.as_ref()
    }

    /// Plans from the vehicle's state at `now_s` to the platform's predicted
    /// state at the touchdown time, over exactly the time that remains.
    /// Inside the freeze time the previous plan is held instead. On error
    /// the planner is unchanged.
    pub fn replan(
        &mut self,
        now_s: f64,
        vehicle: &BoundaryState,
        platform: &impl PlatformPredictor,
    ) -> Result<&Plan, MjtError> {
        self.replan_if(now_s, vehicle, platform, |_| true)
            .map(|(plan, _)| plan)
    }

    /// As [`FixedTimePlanner::replan`], but the new trajectory replaces the
    /// current plan only if `accept` approves it (e.g. it passes
    /// [`crate::check`]); otherwise the previous plan is kept. Returns the
    /// plan in force and whether it is the new one (false inside the freeze
    /// time too). A rejected first plan is an error
    /// ([`MjtError::NoAcceptablePlan`]).
    pub fn replan_if(
        &mut self,
        now_s: f64,
        vehicle: &BoundaryState,
        platform: &impl PlatformPredictor,
        accept: impl FnOnce(&Trajectory) -> bool,
    ) -> Result<(&Plan, bool), MjtError> {
        if !now_s.is_finite() {
            return Err(MjtError::NonFinite("current time"));
        }
        let remaining = self.touchdown_time_s - now_s;
        if remaining <= self.config.freeze_time_s || remaining <= 0.0 {
            let plan = self.plan.as_ref().ok_or(MjtError::TooLate {
                remaining_s: remaining,
                freeze_s: self.config.freeze_time_s,
            })?;
            return Ok((plan, false));
        }
        let target = self.touchdown_state(platform, self.touchdown_time_s);
        let trajectory = Trajectory::new(vehicle, &target, remaining)?;
        if !accept(&trajectory) {
            return match self.plan.as_ref() {
                Some(plan) => Ok((plan, false)),
                None => Err(MjtError::NoAcceptablePlan),
            };
        }
        let plan = self.plan.insert(Plan {
            start_time_s: now_s,
            trajectory,
        });
        Ok((plan, true))
    }

    /// Reference at absolute time `t_s`: the plan up to touchdown, and past
    /// it the platform's predicted state plus the offset (so that a
    /// controller's horizon reaching beyond touchdown keeps following the
    /// platform instead of braking to a stop). `None` before the first plan.
    pub fn reference(&self, t_s: f64, platform: &impl PlatformPredictor) -> Option<Sample> {
        let plan = self.plan.as_ref()?;
        if t_s <= self.touchdown_time_s {
            return Some(plan.trajectory.sample(t_s - plan.start_time_s));
        }
        let s = self.touchdown_state(platform, t_s);
        Some(Sample {
            position_m: s.position_m,
            velocity_mps: s.velocity_mps,
            acceleration_mps2: s.acceleration_mps2,
            ..Sample::default()
        })
    }

    /// Forgets the plan (e.g. after a go-around) and sets a new touchdown time.
    pub fn reset(&mut self, touchdown_time_s: f64) -> Result<(), MjtError> {
        if !touchdown_time_s.is_finite() {
            return Err(MjtError::NonFinite("touchdown time"));
        }
        self.touchdown_time_s = touchdown_time_s;
        self.plan = None;
        Ok(())
    }

    fn touchdown_state(&self, platform: &impl PlatformPredictor, t_s: f64) -> BoundaryState {
        let mut s = platform.predict(t_s);
        s.position_m += self.config.touchdown_offset_m;
        if !self.config.match_acceleration {
            s.acceleration_mps2 = Vector3::zeros();
        }
        s
    }
}

/// The shortest duration in `[min_s, max_s]` (to within `tol_s`) whose
/// trajectory from `start` to `target(T)` is proven feasible, and that
/// trajectory. `target` receives the candidate duration, so a moving
/// platform's predicted state at `now + T` can be used.
///
/// Bisection between an infeasible and a feasible duration: it returns a
/// proven-feasible trajectory always, and the shortest one when feasibility
/// is monotone in T over the range (the usual case; with several feasible
/// islands it may return a later one, or one inside the range where `max_s`
/// itself is infeasible). `Indeterminate` counts as not feasible. An error
/// means no candidate it tried, `max_s` included, proved feasible.
pub fn shortest_feasible_duration(
    start: &BoundaryState,
    target: impl Fn(f64) -> BoundaryState,
    limits: &VehicleLimits,
    deck: Option<&DeckProfile>,
    min_s: f64,
    max_s: f64,
    tol_s: f64,
) -> Result<(f64, Trajectory), MjtError> {
    if !(min_s.is_finite() && max_s.is_finite() && min_s > 0.0 && min_s <= max_s) {
        return Err(MjtError::InvalidSearchRange { min_s, max_s });
    }
    if !(tol_s.is_finite() && tol_s > 0.0) {
        return Err(MjtError::InvalidDuration(tol_s));
    }
    let feasible = |t: f64| -> Result<Option<Trajectory>, MjtError> {
        let traj = Trajectory::new(start, &target(t), t)?;
        Ok(proven_feasible(&traj, limits, deck)?.then_some(traj))
    };
    if let Some(traj) = feasible(min_s)? {
        return Ok((min_s, traj));
    }
    // `max_s` is taken as the feasible end of the bracket on trust and
    // checked only if no shorter duration proves feasible: the bisection
    // usually finds one, and then the (long, cheap but not free) check of
    // `max_s` is never needed.
    let (mut lo, mut hi) = (min_s, max_s);
    let mut best = None;
    while hi - lo > tol_s {
        let mid = 0.5 * (lo + hi);
        match feasible(mid)? {
            Some(traj) => {
                hi = mid;
                best = Some(traj);
            }
            None => lo = mid,
        }
    }
    match best {
        Some(traj) => Ok((hi, traj)),
        None => match feasible(max_s)? {
            Some(traj) => Ok((max_s, traj)),
            None => Err(MjtError::NoFeasibleDuration { min_s, max_s }),
        },
    }
}
