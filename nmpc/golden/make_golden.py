"""Independent NLP solution for the nmpc crate's SQP test, by CasADi + IPOPT.

The problem is the one in tests/common/mod.rs: a planar quadrotor (state
[x, z, theta, vx, vz, omega], input [thrust, torque]) discretised by explicit
Euler with dt = 0.02 s, N = 30, from x0 = (-2, -1, 0.3, 0.5, 0, 0) to the
origin; stage cost e'Qe + (u - u_hover)'R(u - u_hover) for k = 1..N (terminal
weight at N); input box; two rotors T1,2 = T/2 -+ tau/(2 L) in [0.5, 8] N; the
altitude error soft-bounded below by -0.3 m with slack penalty
100 s + 100 s^2. Multiple shooting, IPOPT to 1e-12.

Run: python3 make_golden.py > planar_n30.txt   (casadi from PyPI)
"""
import casadi as ca
import numpy as np

DT, MASS, INERTIA, ARM, G, N = 0.02, 1.2, 0.02, 0.2, 9.81, 30
Q = np.diag([10.0, 10.0, 1.0, 1.0, 1.0, 0.1])
QN = np.diag([100.0, 100.0, 10.0, 10.0, 10.0, 1.0])
R = np.diag([0.1, 1.0])
U_HOVER = np.array([MASS * G, 0.0])


def f(x, u):
    return ca.vertcat(x[3], x[4], x[5], -u[0] / MASS * ca.sin(x[2]), u[0] / MASS * ca.cos(x[2]) - G, u[1] / INERTIA)


def main():
    opti = ca.Opti()
    X = opti.variable(6, N + 1)
    U = opti.variable(2, N)
    S = opti.variable(1, N + 1)
    x0 = np.array([-2.0, -1.0, 0.3, 0.5, 0.0, 0.0])
    opti.subject_to(X[:, 0] == x0)
    cost = 0
    for k in range(N):
        opti.subject_to(X[:, k + 1] == X[:, k] + DT * f(X[:, k], U[:, k]))
        du = U[:, k] - U_HOVER
        cost += ca.mtimes([du.T, R, du])
        opti.subject_to(opti.bounded(0.0, U[0, k], 15.0))
        opti.subject_to(opti.bounded(-2.0, U[1, k], 2.0))
        opti.subject_to(opti.bounded(0.5, 0.5 * U[0, k] - 0.5 / ARM * U[1, k], 8.0))
        opti.subject_to(opti.bounded(0.5, 0.5 * U[0, k] + 0.5 / ARM * U[1, k], 8.0))
    for k in range(1, N + 1):
        e = X[:, k]
        cost += ca.mtimes([e.T, QN if k == N else Q, e])
        opti.subject_to(X[1, k] >= -0.3 - S[0, k])
        opti.subject_to(S[0, k] >= 0)
        cost += 100.0 * S[0, k] + 100.0 * S[0, k] ** 2
    opti.subject_to(S[0, 0] == 0)
    opti.minimize(cost)
    opti.set_initial(U, np.tile(U_HOVER.reshape(2, 1), (1, N)))
    opti.solver("ipopt", {"print_time": False}, {"tol": 1e-12, "print_level": 0, "sb": "yes"})
    sol = opti.solve()
    u = sol.value(U)
    print("# k thrust torque (IPOPT, tol 1e-12), then the optimal cost")
    for k in range(N):
        print(k, repr(float(u[0, k])), repr(float(u[1, k])))
    print("cost", repr(float(sol.value(cost))))


if __name__ == "__main__":
    main()
