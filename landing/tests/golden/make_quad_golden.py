"""Independent solution of the quadrotor NMPC problem by CasADi + IPOPT.

The problem is the one in landing/tests/nmpc_golden.rs, written here from
its definition, not from the crate's code: the paper's vehicle (m = 2.3 kg,
J = diag(0.03, 0.03, 0.06) kg m^2, g = 9.8 m/s^2, an X frame with 0.25 m arms
at 45 degrees, k_q / k_t = 0.016 m, rotor thrusts in [0.5, 11.5] N), state
[p, q (w, x, y, z), v, omega] (ENU, body FLU, Hamilton quaternion body to
world), input [collective thrust, body torque], one RK4 step of 0.01 s with
the input held and the quaternion renormalised; stage cost
e' Q e + (u - u_hover)' R (u - u_hover), e = [p - p_r, log(q_r^-1 q),
v - v_r, omega - omega_r] for k = 1..N (terminal weight Q at N), the paper's
weights (landing::control::paper_state_weight, R = 100 I); rotor thrusts
G^-1 u within their limits at every stage. The start is tilted (roll 0.35,
pitch -0.3 rad, yaw 1.0 rad off the reference) and spinning (1.5, -1.0,
0.8 rad/s), 1.5 m off laterally; the reference descends at 0.3 m/s and yaws
at 1.5 rad/s, so that rotor limits are active at many stages. Multiple shooting, IPOPT to 1e-12 with bounds not relaxed.

Run: python3 make_quad_golden.py 40 > quad_n40.txt   (casadi from PyPI)
     python3 make_quad_golden.py 80 > quad_n80.txt
"""
import sys

import casadi as ca
import numpy as np

DT, MASS, G = 0.01, 2.3, 9.8
INERTIA = np.diag([0.03, 0.03, 0.06])
ARM, YAW_PER_THRUST = 0.25, 0.016
T_MIN, T_MAX = 0.5, 11.5
Q = 1e3 * np.diag([8, 8, 8, 1, 1.125, 0.25, 1, 1, 1, 4, 4, 4])
R = 100.0 * np.eye(4)
DESCENT_MPS, YAW_RATE = 0.3, 1.5


def allocation():
    a = ARM * np.cos(np.pi / 4)
    # (x, y, yaw sign): counter-clockwise rotors react with -k_q / k_t.
    rotors = [(a, -a, -1.0), (-a, a, -1.0), (a, a, 1.0), (-a, -a, 1.0)]
    g = np.zeros((4, 4))
    for i, (x, y, s) in enumerate(rotors):
        g[:, i] = [1.0, y, -x, s * YAW_PER_THRUST]
    return g


def qmul(a, b):
    return ca.vertcat(
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    )


def qconj(q):
    return ca.vertcat(q[0], -q[1], -q[2], -q[3])


def qlog(q):
    v = q[1:4]
    # |v| smoothed by 1e-40: exact to rounding, differentiable at zero.
    vn = ca.sqrt(ca.sumsqr(v) + 1e-40)
    return v * (2.0 * ca.atan2(vn, q[0]) / vn)


def euler(roll, pitch, yaw):
    sr, cr = np.sin(roll / 2), np.cos(roll / 2)
    sp, cp = np.sin(pitch / 2), np.cos(pitch / 2)
    sy, cy = np.sin(yaw / 2), np.cos(yaw / 2)
    return np.array([
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ])


def derivative(s, u):
    q, v, w = s[3:7], s[7:10], s[10:13]
    body_z = ca.vertcat(
        2 * (q[1] * q[3] + q[0] * q[2]),
        2 * (q[2] * q[3] - q[0] * q[1]),
        1 - 2 * (q[1] ** 2 + q[2] ** 2),
    )
    acc = body_z * u[0] / MASS - ca.vertcat(0, 0, G)
    q_dot = 0.5 * qmul(q, ca.vertcat(0, w))
    w_dot = ca.solve(INERTIA, u[1:4] - ca.cross(w, INERTIA @ w))
    return ca.vertcat(v, q_dot, acc, w_dot)


def step(s, u):
    k1 = derivative(s, u)
    k2 = derivative(s + 0.5 * DT * k1, u)
    k3 = derivative(s + 0.5 * DT * k2, u)
    k4 = derivative(s + DT * k3, u)
    raw = s + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.vertcat(raw[0:3], raw[3:7] / ca.norm_2(raw[3:7]), raw[7:13])


def reference(k):
    t = k * DT
    q = euler(0.0, 0.0, YAW_RATE * t)
    return np.concatenate([[0, 0, -DESCENT_MPS * t], q, [0, 0, -DESCENT_MPS], [0, 0, YAW_RATE]])


def start():
    return np.concatenate([[1.5, -1.0, 0.5], euler(0.35, -0.3, 1.0), [0.5, 0.3, -0.2], [1.5, -1.0, 0.8]])


def main():
    n = int(sys.argv[1])
    g_inv = np.linalg.inv(allocation())
    u_hover = np.array([MASS * G, 0, 0, 0])
    opti = ca.Opti()
    X, U = opti.variable(13, n + 1), opti.variable(4, n)
    opti.subject_to(X[:, 0] == start())
    cost = 0
    for k in range(n):
        opti.subject_to(X[:, k + 1] == step(X[:, k], U[:, k]))
        du = U[:, k] - u_hover
        cost += ca.mtimes([du.T, R, du])
        opti.subject_to(opti.bounded(T_MIN, g_inv @ U[:, k], T_MAX))
    for k in range(1, n + 1):
        r = reference(k)
        e = ca.vertcat(X[0:3, k] - r[0:3], qlog(qmul(qconj(r[3:7]), X[3:7, k])), X[7:13, k] - r[7:13])
        cost += ca.mtimes([e.T, Q, e])
    opti.minimize(cost)
    opti.set_initial(U, np.tile(u_hover.reshape(4, 1), (1, n)))
    for k in range(n + 1):
        opti.set_initial(X[:, k], reference(k) if k > 0 else start())
    opti.solver("ipopt", {"print_time": False}, {
        "tol": 1e-12, "constr_viol_tol": 1e-12, "compl_inf_tol": 1e-12,
        "bound_relax_factor": 0.0, "print_level": 0, "sb": "yes", "max_iter": 500,
    })
    sol = opti.solve()
    u = sol.value(U)
    print(f"# N = {n}: k thrust tau_x tau_y tau_z (IPOPT, tol 1e-12), then the optimal cost")
    for k in range(n):
        print(k, *(repr(float(v)) for v in u[:, k]))
    print("cost", repr(float(sol.value(cost))))


if __name__ == "__main__":
    main()
