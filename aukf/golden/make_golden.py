"""Golden reference for the aukf crate, made with filterpy's
UnscentedKalmanFilter and MerweScaledSigmaPoints.

Model: coordinated turn, state [x, y, speed, heading, turn rate], observed
by range and bearing from a station at (-5, 3); heading and bearing wrap to
(-pi, pi]. Variable time step. Run: python3 make_golden.py > ct_range_bearing.txt

Conventions the match depends on (filterpy 2.0.0):
- weights: MerweScaledSigmaPoints(n, alpha, beta, kappa), Q added after the
  transform, P = P- - K S K';
- sigma points x, x + L_i, x - L_i with L the lower Cholesky factor of
  (n + lambda) P (scipy's upper factor's rows), wrapped by residual_x;
- means: x_mean_fn / z_mean_fn take the central point plus the weighted
  wrapped residuals to it (the crate's one-step manifold mean);
- before each update the sigma points are redrawn from (x-, P-), as the
  crate does (filterpy 2.0 does so at the end of predict; the explicit redraw
  below keeps the file reproducible with 1.4.5, which reused the propagated
  points);
- after each update the heading is wrapped (filterpy adds K y plainly).
"""
import math
import sys

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

STATION = np.array([-5.0, 3.0])


def wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def fx(x, dt):
    px, py, v, th, w = x
    if abs(w) > 1e-9:
        px2 = px + v / w * (math.sin(th + w * dt) - math.sin(th))
        py2 = py - v / w * (math.cos(th + w * dt) - math.cos(th))
    else:
        px2 = px + v * dt * math.cos(th)
        py2 = py + v * dt * math.sin(th)
    return np.array([px2, py2, v, wrap(th + w * dt), w])


def hx(x):
    dx, dy = x[0] - STATION[0], x[1] - STATION[1]
    return np.array([math.hypot(dx, dy), math.atan2(dy, dx)])


def residual_x(a, b):
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    d[3] = wrap(d[3])
    return d


def residual_z(a, b):
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    d[1] = wrap(d[1])
    return d


def manifold_mean(residual):
    def mean(sigmas, wm):
        ref = sigmas[0]
        acc = np.zeros_like(ref, dtype=float)
        for s, w in zip(sigmas[1:], wm[1:]):
            acc += w * residual(s, ref)
        out = ref + acc
        return out
    return mean


def main():
    rng = np.random.default_rng(20261213)
    n = 5
    points = MerweScaledSigmaPoints(n, alpha=0.5, beta=2.0, kappa=0.0, subtract=residual_x)
    ukf = UnscentedKalmanFilter(dim_x=n, dim_z=2, dt=0.1, hx=hx, fx=fx, points=points,
                                x_mean_fn=manifold_mean(residual_x), z_mean_fn=manifold_mean(residual_z),
                                residual_x=residual_x, residual_z=residual_z)
    ukf.x = np.array([0.0, 0.0, 2.0, 3.0, 0.3])
    ukf.P = np.diag([0.5, 0.5, 0.2, 0.1, 0.05])
    ukf.Q = np.diag([1e-3, 1e-3, 1e-2, 1e-3, 1e-3])
    ukf.R = np.diag([0.05**2, 0.01**2])
    truth = np.array([0.2, -0.1, 2.1, 3.05, 0.28])
    out = sys.stdout
    out.write("# step dt z(2) x_prior(5) P_prior(25) x_post(5) P_post(25)\n")
    for k in range(60):
        dt = 0.1 + 0.05 * math.sin(0.7 * k)
        truth = fx(truth, dt)
        z = hx(truth) + rng.normal(0.0, [0.05, 0.01])
        z[1] = wrap(z[1])
        ukf.predict(dt=dt)
        x_prior, p_prior = ukf.x.copy(), ukf.P.copy()
        ukf.sigmas_f = ukf.points_fn.sigma_points(ukf.x, ukf.P)
        ukf.update(z)
        ukf.x[3] = wrap(ukf.x[3])
        row = [k, dt, *z, *x_prior, *p_prior.ravel(), *ukf.x, *ukf.P.ravel()]
        out.write(" ".join(repr(float(v)) for v in row) + "\n")


if __name__ == "__main__":
    main()
