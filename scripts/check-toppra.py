#!/usr/bin/env python3
"""Checks `rpar topp --optimizer reachability` against an independent TOPP-RA.

toppra (Pham & Pham's own implementation, collocation constraints, Seidel LP
solver) with pinocchio's RNEA as the inverse dynamics, both from PyPI, read the
same URDF files as rpar. Both solve the grid-point problem of the same joint
paths (N = 200), so the profiles b = ṡ² must agree to the LP solvers'
round-off. Paths: rest-to-rest quintic moves (q' = q'' = 0 at both ends: the
case that used to fail with "torque bound exceeded by 0.0000"), straight joint
lines, and a sine sweep where joints reverse.

Usage: scripts/check-toppra.py [--rpar BIN]   (or `make check-toppra`, which
creates the virtual environment). Exit status 1 if any case disagrees.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio
import toppra
import toppra.algorithm
import toppra.constraint

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
N = 200
# Relative tolerances: duration, and max |Δb| over max b. Durations are more
# sensitive than profiles where b nearly stops (1e-8 of b near 0 is 1e-6 of
# a segment's time).
TOL_DURATION = 1e-5
TOL_PROFILE = 1e-6
# Constraint slack for the independent feasibility check (relative).
TOL_FEASIBLE = 1e-7


def quintic(qa, qb):
    qa, d = np.asarray(qa), np.asarray(qb) - np.asarray(qa)
    return (
        lambda s: qa + d * (10 * s**3 - 15 * s**4 + 6 * s**5),
        lambda s: d * 30 * s**2 * (1 - s) ** 2,
        lambda s: d * (60 * s - 180 * s**2 + 120 * s**3),
    )


def line(qa, qb):
    qa, d = np.asarray(qa), np.asarray(qb) - np.asarray(qa)
    return (lambda s: qa + d * s, lambda s: d, lambda s: 0 * d)


def sweep(q0, amp):
    q0, amp = np.asarray(q0), np.asarray(amp)
    w = 2 * np.pi
    return (
        lambda s: q0 + amp * np.sin(w * s),
        lambda s: amp * w * np.cos(w * s),
        lambda s: -amp * w * w * np.sin(w * s),
    )


CASES = [
    ("ur5", "quintic", quintic([0.0, -1.2, 1.0, -1.4, -1.57, 0.0], [1.2, -0.6, 0.4, -0.8, -1.0, 0.8])),
    ("ur5", "quintic", quintic([-0.5, -1.57, 0.0, -1.57, 0.0, 0.0], [0.5, -1.0, 0.8, -1.0, 0.5, -0.5])),
    ("ur5", "line", line([0.0, -1.2, 1.0, -1.4, -1.57, 0.0], [1.2, -0.6, 0.4, -0.8, -1.0, 0.8])),
    ("ur5", "sweep", sweep([0.0, -1.3, 0.8, -1.2, -1.2, 0.0], [0.6, 0.3, 0.4, 0.5, 0.3, 0.6])),
    ("scorbot-er7", "quintic", quintic([0.0, -1.5, -0.6, 0.0, -0.4], [0.8, -1.4, 0.6, 0.5, 0.4])),
    ("scorbot-er7", "line", line([0.0, -1.5, -0.6, 0.0, -0.4], [0.8, -1.4, 0.6, 0.5, 0.4])),
    ("scorbot-er7", "sweep", sweep([0.0, -1.5, 0.0, 0.0, 0.0], [0.4, 0.05, 0.3, 0.4, 0.5])),
]


class FunctionPath(toppra.interpolator.AbstractGeometricPath):
    """A path on s ∈ [0, 1] from closed-form q, q', q''."""

    def __init__(self, fns, dof):
        self.fns, self._dof = fns, dof

    def __call__(self, ss, order=0):
        f = self.fns[order]
        return np.array([f(s) for s in np.atleast_1d(ss)]) if np.ndim(ss) else f(ss)

    @property
    def dof(self):
        return self._dof

    @property
    def path_interval(self):
        return np.array([0.0, 1.0])


def urdf_joint_limits(urdf):
    """(effort, velocity, coulomb friction) of the movable joints, file order."""
    out = []
    for j in ET.parse(urdf).getroot().iter("joint"):
        if j.get("type") in ("revolute", "continuous", "prismatic"):
            lim, dyn = j.find("limit"), j.find("dynamics")
            friction = float(dyn.get("friction", 0.0)) if dyn is not None else 0.0
            out.append((float(lim.get("effort")), float(lim.get("velocity")), friction))
    return np.array(out)


def run_toppra(urdf, fns, dof):
    model = pinocchio.buildModelFromUrdf(urdf)
    data = model.createData()
    assert model.nv == dof, f"{urdf}: pinocchio has {model.nv} joints, the path {dof}"
    lim = urdf_joint_limits(urdf)
    effort, vel, friction = lim[:, 0], lim[:, 1], lim[:, 2]

    def inv_dyn(q, v, a):
        return pinocchio.rnea(model, data, np.asarray(q), np.asarray(v), np.asarray(a))

    path = FunctionPath(fns, dof)
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.stack([-vel, vel], axis=1)),
        toppra.constraint.JointTorqueConstraint(
            inv_dyn, np.stack([-effort, effort], axis=1), friction, toppra.constraint.DiscretizationType.Collocation
        ),
    ]
    grid = np.linspace(0.0, 1.0, N + 1)
    algo = toppra.algorithm.TOPPRA(constraints, path, gridpoints=grid, solver_wrapper="seidel")
    _, sd, _ = algo.compute_parameterization(0.0, 0.0)
    if sd is None or np.isnan(sd).any():
        return None
    b = sd**2
    return b, duration(b)


def violation(urdf, fns, b):
    """The largest relative excess of a torque or velocity bound at the grid
    points s_0 … s_{N−1} (velocity also at s_N) for the profile b, computed
    with pinocchio: τ_i = RNEA(q, q'√b_i, q' u_i + q'' b_i) + f_c sign(q')."""
    model = pinocchio.buildModelFromUrdf(urdf)
    data = model.createData()
    lim = urdf_joint_limits(urdf)
    effort, vel, friction = lim[:, 0], lim[:, 1], lim[:, 2]
    worst = 0.0
    for i in range(N + 1):
        s = i / N
        q, dq, ddq = (np.asarray(f(s)) for f in fns)
        worst = max(worst, float(np.max(np.abs(dq) * np.sqrt(max(b[i], 0.0)) / vel - 1.0)))
        if i < N:
            u = (b[i + 1] - b[i]) * N / 2.0
            tau = pinocchio.rnea(model, data, q, dq * np.sqrt(max(b[i], 0.0)), dq * u + ddq * b[i]) + friction * np.sign(dq)
            worst = max(worst, float(np.max(np.abs(tau) / effort - 1.0)))
    return worst


def duration(b):
    rb = np.sqrt(np.maximum(b, 0.0))
    return float(np.sum(2.0 / N / (rb[:-1] + rb[1:])))


def run_rpar(rpar, urdf, fns, dof, workdir):
    s = np.arange(2 * N + 1) / (2 * N)
    table = lambda f: [list(map(float, f(x))) for x in s]
    doc = {"ndof": dof, "N": N, "s": list(map(float, s)), "q": table(fns[0]), "dq": table(fns[1]), "ddq": table(fns[2])}
    path_file = os.path.join(workdir, "path.json")
    with open(path_file, "w") as f:
        json.dump(doc, f)
    cmd = [rpar, "topp", "--robot", urdf, "--path", path_file, "--optimizer", "reachability", "--json"]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        return None, out.stderr.strip()
    report = json.loads(out.stdout)
    report = report[0] if isinstance(report, list) else report
    return report, None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    ap.add_argument("--rpar", default=os.path.join(target, "debug", "rpar"))
    args = ap.parse_args()
    failures = 0
    print(f"{'robot':12} {'path':8} {'T rpar (s)':>12} {'T toppra (s)':>13} {'ΔT/T':>9} {'max|Δb|/max b':>14} {'bound (s)':>10}")
    with tempfile.TemporaryDirectory() as work:
        for robot, kind, fns in CASES:
            urdf = os.path.join(ROOT, "assets", "robots", robot, "robot.urdf")
            dof = len(fns[0](0.0))
            ours, err = run_rpar(args.rpar, urdf, fns, dof, work)
            theirs = run_toppra(urdf, fns, dof)
            if ours is None:
                print(f"{robot:12} {kind:8} rpar: {err}; toppra: {'failed' if theirs is None else 'solved'}")
                failures += 0 if theirs is None else 1
                continue
            b_ours, t_ours = np.asarray(ours["b"]), ours["duration"]
            bound = ours.get("lower_bound")
            excess = violation(urdf, fns, b_ours)
            feasible = excess <= TOL_FEASIBLE and bound is not None and bound <= t_ours * (1 + 1e-12)
            if theirs is None:
                # toppra's forward pass returns NaN where the greedy profile
                # stops (b = 0 inside the path); rpar's profile must then
                # at least pass the independent feasibility check.
                failures += 0 if feasible else 1
                print(f"{robot:12} {kind:8} {t_ours:12.6f} {'(fails)':>13} {'':9} {'':14} {bound:10.6f}  feasible by pinocchio: {excess:.1e}")
                continue
            b_theirs, t_theirs = theirs
            dt = (t_ours - t_theirs) / t_theirs
            db = float(np.max(np.abs(b_ours - b_theirs)) / np.max(b_theirs))
            ok = feasible and abs(dt) < TOL_DURATION and db < TOL_PROFILE
            failures += 0 if ok else 1
            print(f"{robot:12} {kind:8} {t_ours:12.6f} {t_theirs:13.6f} {dt:9.1e} {db:14.1e} {bound:10.6f}  feasible by pinocchio: {excess:.1e}{'' if ok else '  DISAGREE'}")
    print("ok: rpar's TOPP-RA agrees with toppra" if failures == 0 else f"{failures} case(s) disagree")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
