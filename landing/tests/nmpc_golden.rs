//! The SQP iterated to convergence solves the quaternion NLP: on a start
//! tilted and spinning, with rotor limits active at many stages, both
//! backends agree with CasADi + IPOPT (golden/quad_n40.txt, quad_n80.txt,
//! made by golden/make_quad_golden.py from the problem's definition) and
//! satisfy the first-order optimality conditions on the manifold.

use landing::control::{QuadNmpcModel, paper_nmpc_config};
use nalgebra::{DMatrix, DVector, SVector, Vector3, Vector4};
use nmpc::{Backend, Condensing, DiscreteModel, Nmpc, Reference, SqpMode, TickStatus};
use quad_model::{Input, POS, QUAT, QuadParams, Quadrotor, RATE, State, VEL, quat};

const DT_S: f64 = 0.01;
const DESCENT_MPS: f64 = 0.3;
const YAW_RATE_RADPS: f64 = 1.5;

fn quad() -> Quadrotor {
    Quadrotor::new(QuadParams::paper()).unwrap()
}

fn state(p: [f64; 3], q: Vector4<f64>, v: [f64; 3], w: [f64; 3]) -> State {
    let mut s = State::zeros();
    s.fixed_rows_mut::<3>(POS).copy_from(&Vector3::from(p));
    s.fixed_rows_mut::<4>(QUAT).copy_from(&q);
    s.fixed_rows_mut::<3>(VEL).copy_from(&Vector3::from(v));
    s.fixed_rows_mut::<3>(RATE).copy_from(&Vector3::from(w));
    s
}

fn start() -> State {
    state(
        [1.5, -1.0, 0.5],
        quat::from_euler(0.35, -0.3, 1.0),
        [0.5, 0.3, -0.2],
        [1.5, -1.0, 0.8],
    )
}

/// Descending at 0.3 m/s and yawing at 1.5 rad/s.
fn references(n: usize) -> Vec<State> {
    (0..=n)
        .map(|k| {
            let t = k as f64 * DT_S;
            state(
                [0.0, 0.0, -DESCENT_MPS * t],
                quat::from_euler(0.0, 0.0, YAW_RATE_RADPS * t),
                [0.0, 0.0, -DESCENT_MPS],
                [0.0, 0.0, YAW_RATE_RADPS],
            )
        })
        .collect()
}

/// `(inputs, cost)` from a golden file.
fn golden(text: &str) -> (Vec<Input>, f64) {
    let mut inputs = Vec::new();
    let mut cost = f64::NAN;
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let f: Vec<&str> = line.split_whitespace().collect();
        if f[0] == "cost" {
            cost = f[1].parse().unwrap();
        } else {
            inputs.push(Input::from_fn(|i, _| f[i + 1].parse().unwrap()));
        }
    }
    (inputs, cost)
}

/// The NMPC of the golden problem: the paper's weights, rotor limits as
/// the only input constraint (the collective/torque box opened), converged
/// cold solve.
fn controller(n: usize, backend: Backend) -> Nmpc<QuadNmpcModel, 13, 12, 4, 4, 0> {
    let quad = quad();
    let mut config = paper_nmpc_config(&quad, n, Condensing::Partial(4));
    config.backend = backend;
    config.input_min = Vector4::new(0.0, -100.0, -100.0, -100.0);
    config.input_max = Vector4::new(200.0, 100.0, 100.0, 100.0);
    config.sqp.cold = SqpMode::Converge {
        max_iterations: 50,
        tol: 1e-10,
    };
    if backend == Backend::Clarabel {
        // Clarabel's criteria are relative to the data's norms (gradients
        // near 1e4): its gap tolerance as tight as it goes.
        config.solver.complementarity_tolerance = 1e-14;
        config.solver.iterative_refinement = true;
    }
    let hover = quad.hover_input();
    Nmpc::new(
        QuadNmpcModel::new(quad, DT_S),
        config,
        Quadrotor::hover_state(&Vector3::zeros()),
        hover,
    )
    .unwrap()
}

/// The NLP's objective (single shooting from the start).
fn nlp_cost(c: &Nmpc<QuadNmpcModel, 13, 12, 4, 4, 0>, u: &[Input], refs: &[State]) -> f64 {
    let cfg = c.config();
    let model = c.model();
    let hover = model.quad.hover_input();
    let mut x = start();
    let mut j = 0.0;
    for (k, uk) in u.iter().enumerate() {
        let du = uk - hover;
        j += du.dot(&(cfg.input_weight * du));
        x = model.step(&x, uk);
        let w = if k + 1 == u.len() {
            cfg.terminal_weight
        } else {
            cfg.state_weight
        };
        let e = model.boxminus(&x, &refs[k + 1]);
        j += e.dot(&(w * e));
    }
    j
}

fn converged(n: usize, backend: Backend) -> (Nmpc<QuadNmpcModel, 13, 12, 4, 4, 0>, Vec<Input>) {
    let mut c = controller(n, backend);
    let refs = references(n);
    let inputs = vec![quad().hover_input(); n];
    let out = c
        .warm_up(
            &start(),
            &Reference {
                states: &refs,
                inputs: &inputs,
            },
        )
        .unwrap();
    assert_eq!(out.status, TickStatus::Solved, "{backend:?} N = {n}");
    assert!(
        out.sqp_iterations > 2 && out.sqp_iterations < 50,
        "{} iterations",
        out.sqp_iterations
    );
    let u = c.predicted_inputs().to_vec();
    (c, u)
}

/// Rows of `G^-1 u` on a bound (within 1e-7 N), as (row, +1 lower / -1 upper).
fn active_rows(u: &Input) -> Vec<(usize, f64)> {
    let quad = quad();
    let (lo, hi) = quad.allocation().rotor_thrust_limits_n();
    let t = quad.allocation().thrusts(u);
    (0..4)
        .filter_map(|r| {
            if t[r] < lo + 1e-7 {
                Some((r, 1.0))
            } else if t[r] > hi - 1e-7 {
                Some((r, -1.0))
            } else {
                None
            }
        })
        .collect()
}

fn agrees_with_ipopt(n: usize, file: &str) {
    let (ipopt_u, ipopt_cost) = golden(file);
    assert_eq!(ipopt_u.len(), n);
    let active = ipopt_u
        .iter()
        .filter(|u| !active_rows(u).is_empty())
        .count();
    assert!(active >= 10, "rotor limits active at only {active} stages");
    for backend in [Backend::Riccati, Backend::Clarabel] {
        let (c, u) = converged(n, backend);
        let refs = references(n);
        // The model is the one IPOPT solved: its inputs cost the same here.
        approx::assert_relative_eq!(
            nlp_cost(&c, &ipopt_u, &refs),
            ipopt_cost,
            max_relative = 1e-12
        );
        // IPOPT stops at 1e-12 with its bounds unrelaxed.
        for (k, (a, b)) in u.iter().zip(&ipopt_u).enumerate() {
            assert!(
                (a - b).amax() < 1e-6,
                "{backend:?} N = {n} stage {k}: {a:?} vs {b:?}"
            );
        }
        let ours = nlp_cost(&c, &u, &refs);
        approx::assert_relative_eq!(ours, ipopt_cost, max_relative = 1e-9);
    }
}

#[test]
fn converged_sqp_agrees_with_ipopt_at_n40() {
    agrees_with_ipopt(40, include_str!("golden/quad_n40.txt"));
}

#[test]
fn converged_sqp_agrees_with_ipopt_at_n80() {
    agrees_with_ipopt(80, include_str!("golden/quad_n80.txt"));
}

/// KKT on the manifold: at every stage the cost's gradient in the inputs
/// (central differences through the nonlinear model) is balanced by the
/// active rotor rows with multipliers of the right sign, `grad = sum
/// lambda_r s_r c_r`, `lambda_r >= 0`. The cost is ~3e6: central-difference
/// rounding with h = 1e-5 is ~1e-16 * 3e6 / 1e-5 ~ 3e-5, truncation
/// ~h^2 |f'''| ~ 1e-6; gradients of a point 1e-6 off the optimum are 2e-4
/// (R = 100 alone gives 200 per unit): a residual of 1e-3 is 5e-6 of input.
#[test]
fn converged_sqp_satisfies_first_order_optimality_on_the_manifold() {
    let n = 40;
    let (c, u) = converged(n, Backend::Riccati);
    let refs = references(n);
    let inverse = *quad().allocation().inverse();
    let h = 1e-5;
    let mut active_stages = 0;
    for k in 0..n {
        let g = SVector::<f64, 4>::from_fn(|i, _| {
            let mut up = u.clone();
            let mut dn = u.clone();
            up[k][i] += h;
            dn[k][i] -= h;
            (nlp_cost(&c, &up, &refs) - nlp_cost(&c, &dn, &refs)) / (2.0 * h)
        });
        let rows = active_rows(&u[k]);
        let residual = if rows.is_empty() {
            g.amax()
        } else {
            active_stages += 1;
            let normals =
                DMatrix::from_fn(4, rows.len(), |i, j| rows[j].1 * inverse[(rows[j].0, i)]);
            let g = DVector::from_column_slice(g.as_slice());
            let lambda = normals.clone().svd(true, true).solve(&g, 1e-12).unwrap();
            assert!(
                lambda.iter().all(|&l| l >= -1e-3),
                "stage {k}: multipliers {lambda}"
            );
            (g - normals * lambda).amax()
        };
        assert!(residual < 1e-3, "stage {k}: gradient residual {residual}");
    }
    assert!(
        active_stages >= 10,
        "{active_stages} stages with rotor limits active"
    );
}
