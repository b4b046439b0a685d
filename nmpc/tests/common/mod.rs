//! A planar quadrotor with an exact discrete model (explicit Euler), and a
//! controller configuration with every kind of constraint active.
#![allow(dead_code)]

use nalgebra::{SMatrix, SVector, Vector2, vector};
use nmpc::{
    Condensing, DiscreteModel, InputConstraint, LoadShedding, NmpcConfig, SoftConstraint,
    SolverSettings, SqpSettings,
};

pub const DT: f64 = 0.02;
pub const MASS: f64 = 1.2;
pub const INERTIA: f64 = 0.02;
pub const ARM: f64 = 0.2;
pub const G: f64 = 9.81;

pub type X = SVector<f64, 6>;
pub type U = Vector2<f64>;

/// State [x, z, theta, vx, vz, omega], input [thrust, torque].
#[derive(Clone, Copy)]
pub struct Planar;

fn f(x: &X, u: &U) -> X {
    let (s, c) = x[2].sin_cos();
    vector![
        x[3],
        x[4],
        x[5],
        -u[0] / MASS * s,
        u[0] / MASS * c - G,
        u[1] / INERTIA
    ]
}

impl DiscreteModel<6, 6, 2> for Planar {
    fn step(&self, x: &X, u: &U) -> X {
        x + f(x, u) * DT
    }
    fn linearize(&self, x: &X, u: &U) -> (X, SMatrix<f64, 6, 6>, SMatrix<f64, 6, 2>) {
        let (s, c) = x[2].sin_cos();
        let mut a = SMatrix::<f64, 6, 6>::identity();
        a[(0, 3)] = DT;
        a[(1, 4)] = DT;
        a[(2, 5)] = DT;
        a[(3, 2)] = -u[0] / MASS * c * DT;
        a[(4, 2)] = -u[0] / MASS * s * DT;
        let mut b = SMatrix::<f64, 6, 2>::zeros();
        b[(3, 0)] = -s / MASS * DT;
        b[(4, 0)] = c / MASS * DT;
        b[(5, 1)] = DT / INERTIA;
        (self.step(x, u), a, b)
    }
}

pub fn hover() -> U {
    Vector2::new(MASS * G, 0.0)
}

/// Two rotors at +-ARM: T1 = T/2 - tau/(2 ARM), T2 = T/2 + tau/(2 ARM) in [0.5, 8] N.
/// Soft: altitude error z - z_ref >= lower (set per stage).
pub fn config(n: usize, condensing: Condensing) -> NmpcConfig<6, 2, 2, 1> {
    let alloc = SMatrix::<f64, 2, 2>::new(0.5, -0.5 / ARM, 0.5, 0.5 / ARM);
    NmpcConfig {
        horizon: n,
        state_weight: SMatrix::from_diagonal(&vector![10.0, 10.0, 1.0, 1.0, 1.0, 0.1]),
        input_weight: SMatrix::from_diagonal(&vector![0.1, 1.0]),
        terminal_weight: SMatrix::from_diagonal(&vector![100.0, 100.0, 10.0, 10.0, 10.0, 1.0]),
        input_min: Vector2::new(0.0, -2.0),
        input_max: Vector2::new(15.0, 2.0),
        input_constraint: InputConstraint {
            matrix: alloc,
            lower: Vector2::repeat(0.5),
            upper: Vector2::repeat(8.0),
        },
        soft_constraint: SoftConstraint {
            matrix: SMatrix::<f64, 1, 6>::new(0.0, 1.0, 0.0, 0.0, 0.0, 0.0),
            linear_penalty: 100.0,
            quadratic_penalty: 100.0,
        },
        backend: nmpc::Backend::Clarabel,
        condensing,
        sqp: SqpSettings {
            tick_time_limit_s: 10.0,
            ..SqpSettings::default()
        },
        shedding: LoadShedding::default(),
        solver: SolverSettings {
            primal_tolerance: 1e-10,
            complementarity_tolerance: 1e-10,
            time_limit_s: 10.0,
            ..SolverSettings::default()
        },
    }
}
