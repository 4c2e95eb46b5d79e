#!/usr/bin/env python3
"""Benchmark `scara identify` against the same fit done with scipy.optimize.least_squares.

One run: `scara synth` writes a 20 s, 1 kHz closed-loop log of a robot with known true
parameters; `scara identify` fits it (timed as a whole process: reading the CSV, the
separable fit, the statistics); then this script fits the same log with the same model
and preprocessing (zero-phase Butterworth on positions, central differences, the
zero-order-hold half-sample shift, first-order filtered acceleration in the Gaussian
term, parallel filtering of measured and predicted torque, trimmed edges), all 13
parameters at once with scipy's trust-region least squares from the paper's nominal
values, a plain pass followed by a Huber pass as the Rust fit does. Both sets of
parameter errors against the truth are printed, and those of `scara identify --refine`
(the output-error refinement, also timed as a whole process).

    python tools/bench_identify.py --scara target/release/scara

Needs numpy and scipy (tools/requirements-bench.txt).
"""

import argparse
import math
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import butter, sosfiltfilt

NAMES = ["m1", "m2", "m4", "fc1", "fc2", "fs1", "fs2", "fv1", "fv2", "ws", "d", "c", "l"]
NOMINAL = dict(m1=0.5, m2=0.5, m4=3.0, fc1=0.32, fc2=0.44, fs1=0.4, fs2=0.6, fv1=0.04,
               fv2=0.03, ws=0.04, d=1.16, c=2.08, l=0.18)
POSITION_CUTOFF, TORQUE_CUTOFF, ORDER = 25.0, 8.0, 4
ACCEL_TAU, SIGN_EPS, ACCEL_EPS = 5e-3, 1e-3, 0.5


def ramp_sign(x):
    """sgn(x) beyond |x| = 1, the odd C3 septic of the model crate's ramp inside."""
    x2 = x * x
    inside = x * (35.0 + x2 * (-35.0 + x2 * (21.0 - 5.0 * x2))) / 16.0
    return np.where(np.abs(x) >= 1.0, np.sign(x), inside)


def lowpass(cutoff, rate):
    sos = butter(ORDER, cutoff, fs=rate, output="sos")
    pad = math.ceil(6.0 * rate / cutoff)
    return lambda x: sosfiltfilt(sos, x, axis=-1, padtype="odd", padlen=min(pad, x.shape[-1] - 1))


class Problem:
    """The log, preprocessed once; residuals of the parallel-filtered inverse dynamics."""

    def __init__(self, csv, geometry, gaussian):
        self.gaussian = gaussian
        data = np.genfromtxt(csv, delimiter=",", names=True)
        t = data["time"]
        self.dt = (t[-1] - t[0]) / (len(t) - 1)
        rate = 1.0 / self.dt
        fpos = lowpass(POSITION_CUTOFF, rate)
        self.ftau = lowpass(TORQUE_CUTOFF, rate)
        q = fpos(np.vstack([data["q1"], data["q2"]]))
        self.q2 = q[1]
        self.v = np.gradient(q, self.dt, axis=1, edge_order=1)
        self.a = np.gradient(self.v, self.dt, axis=1, edge_order=1)
        alpha = 1.0 - math.exp(-self.dt / ACCEL_TAU)
        af = np.empty_like(self.a)
        y = self.a[:, 0].copy()
        for k in range(self.a.shape[1]):
            y += alpha * (self.a[:, k] - y)
            af[:, k] = y
        self.af = af
        tau = np.vstack([data["tau1"], data["tau2"]])
        held = 0.5 * (np.concatenate([tau[:, :1], tau[:, :-1]], axis=1) + tau)
        trim = max(math.ceil(2 * rate / POSITION_CUTOFF), math.ceil(2 * rate / TORQUE_CUTOFF))
        self.keep = slice(trim, len(t) - trim)
        self.measured = self.ftau(held)[:, self.keep]
        self.g = geometry

    def torque(self, p):
        m1, m2, m4, fc1, fc2, fs1, fs2, fv1, fv2, ws, d, c, l = p
        g = self.g
        a = (g["I1"] + g["I2"] + m1 * g["c1"] ** 2 + g["m3"] * g["l3"] ** 2
             + (m2 + m4) * g["l1"] ** 2 + m2 * g["c2"] ** 2 + m4 * g["l2"] ** 2)
        b = g["l1"] * (m2 * g["c2"] + m4 * g["l2"])
        delta = g["I2"] + m2 * g["c2"] ** 2 + m4 * g["l2"] ** 2
        s, co = np.sin(self.q2), np.cos(self.q2)
        (v1, v2), (a1, a2) = self.v, self.a
        h = b * s
        t1 = (a + 2 * b * co) * a1 + (delta + b * co) * a2 - h * v2 * v1 - h * (v1 + v2) * v2
        t2 = (delta + b * co) * a1 + delta * a2 + h * v1 * v1
        rigid = np.vstack([t1, t2])
        fc, fs, fv = np.array([[fc1], [fc2]]), np.array([[fs1], [fs2]]), np.array([[fv1], [fv2]])
        v, af = self.v, self.af
        sv = np.tanh(v / SIGN_EPS)
        sa = ramp_sign(af / ACCEL_EPS)
        stribeck = (fc + (fs - fc) * np.exp(-(v / ws) ** 2)) * sv + fv * v
        # The width reads the exact signs: v_i = a ws (d sgn a + c sgn v).
        vi = af * ws * (d * np.sign(af) + c * np.sign(v))
        with np.errstate(divide="ignore", invalid="ignore"):
            gauss = np.where(vi != 0.0, np.exp(-np.square(np.divide(v, vi, where=vi != 0.0, out=np.ones_like(v)))), 0.0)
        amplitude = sv * sa * fs + fc * l
        if self.gaussian == "odd":
            amplitude = sv * amplitude
        friction = stribeck - amplitude * gauss
        return self.ftau(rigid + friction)[:, self.keep]

    def residual(self, x):
        return (self.measured - self.torque(unpack(x))).ravel()


def pack(p):
    """Search variables: fs = fc + Δ (Δ ≥ 0) and ln ωs, so that box bounds suffice."""
    return np.array([p["m1"], p["m2"], p["m4"], p["fc1"], p["fc2"], p["fs1"] - p["fc1"],
                     p["fs2"] - p["fc2"], p["fv1"], p["fv2"], math.log(p["ws"]), p["d"], p["c"], p["l"]])


def unpack(x):
    m1, m2, m4, fc1, fc2, d1, d2, fv1, fv2, lws, d, c, l = x
    return [m1, m2, m4, fc1, fc2, fc1 + d1, fc2 + d2, fv1, fv2, math.exp(lws), d, c, l]


def scipy_fit(problem):
    x0 = pack(NOMINAL)
    lower = [0.0] * 9 + [math.log(1e-4), 0.0, 0.0, 0.0]
    upper = [np.inf] * 9 + [math.log(10.0), np.inf, np.inf, np.inf]
    first = least_squares(problem.residual, x0, bounds=(lower, upper), x_scale="jac")
    r = first.fun
    scale = 1.345 * 1.4826 * np.median(np.abs(r))
    second = least_squares(problem.residual, first.x, bounds=(lower, upper), x_scale="jac",
                           loss="huber", f_scale=scale)
    p = unpack(second.x)
    p[10], p[11] = min(p[10], p[11]), max(p[10], p[11])  # the c ≥ d convention
    return dict(zip(NAMES, p)), first.nfev + second.nfev, second.status


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scara", default="target/release/scara", help="the scara binary")
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--gaussian", choices=["odd", "printed"], default="odd",
                        help="form of the Gaussian reversal term, of the truth and of both fits")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        subprocess.run([args.scara, "synth", "--out", str(tmp), "--duration", str(args.duration),
                        "--seed", str(args.seed), "--gaussian", args.gaussian], check=True,
                       stdout=subprocess.DEVNULL)
        truth_file = tomllib.loads((tmp / "truth.toml").read_text())
        truth = {**{k: truth_file[k] for k in ("m1", "m2", "m4")}, **truth_file["friction"]}
        log = tmp / "train.csv"

        start = time.perf_counter()
        subprocess.run([args.scara, "identify", str(log), "--gaussian", args.gaussian,
                        "--out", str(tmp / "fitted.toml")],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        rust_seconds = time.perf_counter() - start
        rust = tomllib.loads((tmp / "fitted.toml").read_text())

        start = time.perf_counter()
        subprocess.run([args.scara, "identify", str(log), "--refine", "--gaussian", args.gaussian,
                        "--out", str(tmp / "refined.toml")],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        refine_seconds = time.perf_counter() - start
        refined = tomllib.loads((tmp / "refined.toml").read_text())

        start = time.perf_counter()
        problem = Problem(log, truth_file, args.gaussian)
        fitted, nfev, status = scipy_fit(problem)
        scipy_seconds = time.perf_counter() - start
        residuals = problem.measured.size

    print(f"log: {args.duration:g} s at 1 kHz, {residuals} residuals after trimming")
    print(f"scara identify (whole process): {rust_seconds:.3f} s")
    print(f"scara identify --refine (whole process): {refine_seconds:.3f} s")
    print(f"scipy least_squares (preprocess + fit): {scipy_seconds:.3f} s, {nfev} residual evaluations, status {status}")
    print(f"{'param':6} {'truth':>9} {'scara':>9} {'err %':>7} {'refined':>9} {'err %':>7} {'scipy':>9} {'err %':>7}")
    for name in NAMES:
        t = truth[name]
        r, f, s = rust[name], refined[name], fitted[name]
        print(f"{name:6} {t:9.5f} {r:9.5f} {100 * (r - t) / t:+7.2f} {f:9.5f} {100 * (f - t) / t:+7.2f}"
              f" {s:9.5f} {100 * (s - t) / t:+7.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
