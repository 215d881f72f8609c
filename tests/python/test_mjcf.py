#!/usr/bin/env python3
"""Checks `pardyn export-mjcf` against pardyn itself, in MuJoCo.

    python3 tests/python/test_mjcf.py PARDYN ROOT SCRATCH

PARDYN is the pardyn binary, ROOT the repository (for workloads/), SCRATCH
an empty folder for the files written. For each case below (robot file,
workload and trajectory shipped in workloads/), three checks (docs/mjcf.md):

1. loads: MuJoCo compiles the exported model; at qpos0 every loop closure
   (leg joint-centre site against platform site, and a platform U-joint's
   cross site against its platform site) holds to 1e-12 m and the actuated
   joints' qpos equal pardyn's q_i at home.
2. static: at rest at home, the actuator forces tau and the constraint
   forces lambda (three per leg, three more per platform U-joint) that
   balance gravity in the open tree, qfrc_bias = A tau + J_c^T lambda
   (A: the actuators' generalised forces for unit controls, J_c: the loop
   closures' Jacobian; least squares, since a U-joint's second point
   repeats one row), equal `pardyn inverse` at home at rest to 1e-9
   relative.
3. tracking: pardyn's inverse-dynamics forces along the trajectory (taken
   at the middle of every MuJoCo step, `pardyn run` sampling the shipped
   trajectory at twice MuJoCo's rate), applied open loop from the
   trajectory's consistent initial state, keep the platform within
   POSITION_TOLERANCE and ANGLE_TOLERANCE of the trajectory over its first
   second (the robot without Coulomb friction, see CASES).
4. and the same forces on a model whose platform is 0.1 % heavier miss
   those tolerances by more than ten times: the check can fail;
5. where the tracking error is above round-off (1e-7 m), halving the step
   divides it by three or more: what is left is the discretisation.

The last line is `N passed, M failed`; the exit status is non-zero on failure.
"""

import csv
import math
import re
import subprocess
import sys
import tomllib
from checks import Checks
from pathlib import Path

try:
    import mujoco
    import numpy as np
    import pyarrow.parquet as pq
except ImportError as error:
    print(f"test_mjcf.py: error: {error}; pip install mujoco pyarrow", file=sys.stderr)
    sys.exit(2)

# MuJoCo's step, s: the exporter's default (pardyn::export::mjcf::DEFAULT_TIMESTEP).
TIMESTEP = 2.5e-4
# How long the open-loop forces are applied, s.
HORIZON = 1.0
# Static forces: relative to the largest |tau|.
STATIC_TOLERANCE = 1e-9
# Loop closure at qpos0, m: the model is written at a consistent pose, so
# only rounding of the written numbers (17 significant digits) is left.
CLOSURE_TOLERANCE = 1e-12

# Tracking: the largest platform position (m) and orientation (rad) error
# over the horizon (docs/mjcf.md, "What the test measures"). The error left
# is second order in the step (the loop closures' time constant is four
# steps and the forces are applied at each step's midpoint) and grows with
# the robot's open-loop instability; the bounds are what the physics gives
# at twice the default step on the least stable shipped robot (the 6-RUS:
# 9.9e-6 m, 8.6e-5 rad), so a right model at the default step is about four
# times inside them, and a model 0.1 % off in the platform's mass misses
# them by ten times or more (checked below).
POSITION_TOLERANCE = 1e-5
ANGLE_TOLERANCE = 1e-4
# The perturbation that must fail the tracking: platform mass times this.
WRONG_MASS = 1.001
# Halving the step must divide the position error by at least this (4 for
# a second-order error), where the error is above the round-off floor.
CONVERGENCE_RATIO = 3.0
CONVERGENCE_FLOOR = 1e-7

# (name, robot file, workload, trajectory). Coulomb friction is taken out
# of the robot for tracking (docs/mjcf.md, "Friction"): pardyn's
# coulomb * sign(qd) and MuJoCo's dry friction differ where a joint's speed
# crosses zero, which the open-loop forces cannot absorb.
CASES = [
    ("seed 6-UPS, paper trajectory", "robots/seed.toml", "seed-paper.toml", "paper"),
    ("6-RUS, helix", "robots/rus.toml", "rus.toml", "helix"),
    ("6-RUS with tilted U-joints, helix", "robots/rus-tilted.toml", "rus.toml", "helix"),
    ("6-PUS, quintic moves", "robots/pus.toml", "pus.toml", "moves"),
    ("industrial 6-UPS, circle", "robots/industrial.toml", "sizing-industrial.toml", "circle"),
    ("translational 3-UPU, helix", "robots/tsai-3upu.toml", "tsai-3upu.toml", "helix"),
    ("rotary Delta, pick-and-place", "robots/delta.toml", "delta-pick.toml", "pick-and-place"),
]

CHECKS = Checks()
check = CHECKS.check


def run(*args) -> None:
    done = subprocess.run([str(a) for a in args], capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, args))}: exit {done.returncode}\n{done.stderr}")


def export(pardyn: Path, robot: Path, out: Path, pose, timestep: float = TIMESTEP) -> mujoco.MjModel:
    run(pardyn, "export-mjcf", robot, "--out", out, "--timestep", repr(timestep),
        "--pose", ",".join(repr(float(v)) for v in pose))
    return mujoco.MjModel.from_xml_path(str(out))


def rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), pardyn's pose convention."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(yaw), math.sin(yaw))
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


def angle_between(a: np.ndarray, b) -> float:
    """Angle of the rotation taking `a` to `b` (3x3, or 9 row-major), from
    both its sine and cosine, so that tiny angles keep their digits."""
    r = a.T @ np.asarray(b).reshape(3, 3)
    sine = np.linalg.norm([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2.0
    return math.atan2(sine, (np.trace(r) - 1.0) / 2.0)


def legs(m: mujoco.MjModel) -> range:
    """The legs' numbers, 1 to n, one actuator each."""
    return range(1, m.nu + 1)


def closure_jacobian(m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    """J_c (3 n + 3 u rows, nv columns): velocity of each leg's joint centre
    minus the platform's velocity at the same point, then the same for the
    point on each platform U-joint's platform-side axis (u of them), on its
    cross body."""
    def relative(site: str, body: str) -> np.ndarray:
        point = d.site(site).xpos.copy()
        leg = np.zeros((3, m.nv))
        plat = np.zeros((3, m.nv))
        mujoco.mj_jac(m, d, leg, None, point, m.body(body).id)
        mujoco.mj_jac(m, d, plat, None, point, m.body("platform").id)
        return leg - plat

    rows = [relative(f"leg{i}_s", f"leg{i}_link3") for i in legs(m)]
    rows += [relative(f"leg{i}_u", f"leg{i}_cross") for i in crossed_legs(m)]
    return np.vstack(rows)


def crossed_legs(m: mujoco.MjModel) -> list:
    """The legs with a U-joint at the platform: those with a cross site."""
    return [i for i in legs(m) if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"leg{i}_u") >= 0]


def closure_gap(m: mujoco.MjModel, d: mujoco.MjData) -> float:
    """The largest loop-closure error, m: joint centres apart, or a U-joint's
    cross's point off the platform's."""
    points = [float(np.linalg.norm(d.site(f"leg{i}_s").xpos - d.site(f"platform_s{i}").xpos))
              for i in legs(m)]
    axes = [float(np.linalg.norm(d.site(f"leg{i}_u").xpos - d.site(f"platform_u{i}").xpos))
            for i in crossed_legs(m)]
    return max(points + axes)


def pardyn_at_rest(pardyn: Path, robot: Path, pose, scratch: Path) -> dict:
    """`pardyn inverse` at `pose`, at rest: the output row's columns."""
    names = ["x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz", "wx", "wy", "wz",
             "ax", "ay", "az", "dwx", "dwy", "dwz"]
    states, out = scratch / "rest.csv", scratch / "rest-inverse.csv"
    with open(states, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        w.writerow([repr(float(v)) for v in pose] + ["0"] * 12)
    run(pardyn, "inverse", "--robot", robot, "--states", states, "--out", out, "--quiet")
    with open(out, newline="") as f:
        row = next(csv.DictReader(f))
    if row["status"] != "ok":
        raise AssertionError(f"pardyn inverse at {pose}: status {row['status']}")
    return row


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(f"no TOML for {v!r}")


def sampling_workload(robot: Path, trajectory: dict, rate: float) -> str:
    """A workload with only `trajectory`, sampled at `rate`, its samples written."""
    lines = ['name = "mjcf-tracking"', f"robot = {toml_value(str(robot))}",
             "[output]", "samples = true", "[[trajectories]]"]
    tables = []
    for key, value in trajectory.items():
        if key == "rate":
            continue
        if isinstance(value, list) and value and isinstance(value[0], dict):
            tables.append((key, value))
        else:
            lines.append(f"{key} = {toml_value(value)}")
    lines.append(f"rate = {rate!r}")
    for key, items in tables:
        for item in items:
            lines.append(f"[[trajectories.{key}]]")
            lines += [f"{k} = {toml_value(v)}" for k, v in item.items()]
    return "\n".join(lines) + "\n"


def case(pardyn: Path, root: Path, scratch: Path, spec) -> None:
    name, robot_rel, workload_rel, trajectory_name = spec
    robot = (root / "workloads" / robot_rel).resolve()
    robot_file = tomllib.loads(robot.read_text())
    if "wrench" in robot_file:
        raise SystemExit(f"{robot}: the test applies no external wrench; pick a robot without one")
    home = robot_file["home"]
    n = len(robot_file["legs"])
    crosses = sum(1 for leg in robot_file["legs"] if leg.get("platform_joint", "S") == "U")
    scratch.mkdir(parents=True, exist_ok=True)
    home_row = pardyn_at_rest(pardyn, robot, home, scratch)
    tau_pardyn = np.array([float(home_row[f"tau_{i}"]) for i in range(1, n + 1)])
    q_pardyn = np.array([float(home_row[f"q_{i}"]) for i in range(1, n + 1)])
    home_model = {}

    def loads():
        m = export(pardyn, robot, scratch / "home.xml", home)
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        gap = closure_gap(m, d)
        assert gap <= CLOSURE_TOLERANCE, f"loop closure at qpos0: {gap:.3e} m"
        assert m.nu == n and m.neq == n + crosses, (m.nu, m.neq)
        q = np.array([d.qpos[m.jnt_qposadr[m.actuator_trnid[a, 0]]] for a in range(n)])
        assert np.allclose(q, q_pardyn, rtol=0, atol=1e-12), f"qpos {q} vs pardyn q {q_pardyn}"
        home_model["m"] = m
        print(f"     {name}: nq {m.nq}, nv {m.nv}, closure gap {gap:.2e} m")

    def static():
        m = home_model["m"]
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        bias = d.qfrc_bias.copy() - d.qfrc_passive
        jc = closure_jacobian(m, d)
        actuation = np.zeros((m.nv, m.nu))
        for a in range(m.nu):
            d.ctrl[:] = 0
            d.ctrl[a] = 1
            mujoco.mj_forward(m, d)
            actuation[:, a] = d.qfrc_actuator
        system = np.hstack([actuation, jc.T])
        solution = np.linalg.lstsq(system, bias, rcond=None)[0]
        residual = np.abs(system @ solution - bias).max()
        tau = solution[: m.nu]
        error = np.abs(tau - tau_pardyn).max() / np.abs(tau_pardyn).max()
        print(f"     {name}: MuJoCo tau {np.array2string(tau, precision=9)}")
        print(f"     {name}: pardyn tau {np.array2string(tau_pardyn, precision=9)}; "
              f"relative difference {error:.2e}, residual {residual:.1e}")
        assert error <= STATIC_TOLERANCE, f"static forces differ by {error:.3e} relative"

    def tracking_samples(timestep: float):
        """pardyn's states and forces along the trajectory at twice MuJoCo's
        rate, for the robot without its Coulomb friction."""
        text = re.sub(r"(?m)^coulomb\s*=.*$", "", robot.read_text())
        frictionless = scratch / "robot-without-coulomb.toml"
        frictionless.write_text(text)
        workload = tomllib.loads((root / "workloads" / workload_rel).read_text())
        trajectory = next(t for t in workload["trajectories"] if t["name"] == trajectory_name)
        text = sampling_workload(frictionless, trajectory, 2.0 / timestep)
        (scratch / "tracking.toml").write_text(text)
        out = scratch / "tracking"
        run(pardyn, "run", scratch / "tracking.toml", "--out", out, "--samples", "--quiet")
        table = pq.read_table(out / "samples.parquet").to_pydict()
        steps = round(HORIZON / timestep)
        rows = min(len(table["t"]), 2 * steps + 1)
        steps = (rows - 1) // 2
        bad = [s for s in table["status"][:rows] if s != "ok"]
        assert not bad, f"pardyn could not compute {len(bad)} samples: {bad[:3]}"
        col = {k: np.array(v[:rows], dtype=float) for k, v in table.items()
               if k not in ("status", "case_id")}
        assert np.allclose(col["t"], np.arange(rows) * timestep / 2, atol=1e-12)
        return frictionless, col, steps, timestep

    def track(frictionless: Path, col: dict, steps: int, timestep: float,
              platform_mass_factor: float = 1.0):
        """Largest position and angle errors and loop-closure gap over `steps`."""
        pose = np.stack([col[k] for k in ["x", "y", "z", "roll", "pitch", "yaw"]], axis=1)
        tau = np.stack([col[f"tau_{i}"] for i in range(1, n + 1)], axis=1)
        m = export(pardyn, frictionless, scratch / "start.xml", pose[0], timestep)
        assert abs(m.opt.timestep - timestep) < 1e-18, m.opt.timestep
        platform = m.body("platform").id
        m.body_mass[platform] *= platform_mass_factor
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        # Initial velocity: the platform's twist from the trajectory, the
        # legs' joint rates from the loop closures (J_c qvel = 0; more rows
        # than leg joints where a platform U-joint repeats a row, all
        # consistent, so least squares solves them exactly).
        free = m.joint("platform")
        v0 = np.array([col[k][0] for k in ["vx", "vy", "vz"]])
        w0 = np.array([col[k][0] for k in ["wx", "wy", "wz"]])
        r0 = rotation(*pose[0, 3:])
        platform_dofs = np.arange(free.dofadr[0], free.dofadr[0] + 6)
        leg_dofs = np.setdiff1d(np.arange(m.nv), platform_dofs)
        qvel = np.zeros(m.nv)
        qvel[platform_dofs] = np.concatenate([v0, r0.T @ w0])  # free joint: angular in body axes
        jc = closure_jacobian(m, d)
        qvel[leg_dofs] = np.linalg.lstsq(jc[:, leg_dofs], -jc[:, platform_dofs] @ qvel[platform_dofs],
                                         rcond=None)[0]
        start = np.abs(jc @ qvel).max()
        assert start <= 1e-12 * max(1.0, np.abs(qvel).max()), f"J_c qvel = {start:.3e} at the start"
        d.qvel[:] = qvel
        mujoco.mj_forward(m, d)
        position_error = angle_error = gap = 0.0
        for k in range(steps):
            # The force at the step's midpoint: RK4 holds ctrl over the step.
            d.ctrl[:] = tau[2 * k + 1]
            mujoco.mj_step(m, d)
            ref = pose[2 * k + 2]
            position_error = max(position_error, float(np.linalg.norm(d.xpos[platform] - ref[:3])))
            angle_error = max(angle_error, angle_between(rotation(*ref[3:]), d.xmat[platform]))
            gap = max(gap, closure_gap(m, d))
        travel = float(np.linalg.norm(pose[2 * steps, :3] - pose[0, :3]))
        return position_error, angle_error, gap, travel

    samples = {}

    def tracking():
        run_ = tracking_samples(TIMESTEP)
        samples["run"] = run_
        position_error, angle_error, gap, travel = track(*run_)
        samples["error"] = position_error
        steps = run_[2]
        print(f"     {name}: over {steps * TIMESTEP} s ({steps} steps of {TIMESTEP} s, platform "
              f"travel {travel:.4f} m): max position error {position_error:.3e} m, max angle "
              f"error {angle_error:.3e} rad, max loop-closure gap {gap:.3e} m")
        assert position_error <= POSITION_TOLERANCE, f"position error {position_error:.3e} m"
        assert angle_error <= ANGLE_TOLERANCE, f"angle error {angle_error:.3e} rad"

    def wrong_model():
        position_error, angle_error, _, _ = track(*samples["run"], WRONG_MASS)
        print(f"     {name}: platform mass x {WRONG_MASS}: max position error "
              f"{position_error:.3e} m, max angle error {angle_error:.3e} rad")
        assert position_error > 10 * POSITION_TOLERANCE or angle_error > 10 * ANGLE_TOLERANCE

    def convergence():
        position_error, _, _, _ = track(*tracking_samples(TIMESTEP / 2))
        ratio = samples["error"] / position_error
        print(f"     {name}: at half the step the position error is {position_error:.3e} m, "
              f"{ratio:.2f} times smaller")
        assert ratio >= CONVERGENCE_RATIO, f"halving the step divides the error by {ratio:.2f}"

    check(f"{name}: MuJoCo loads the model, loops closed at qpos0", loads)
    if "m" in home_model:
        check(f"{name}: static actuator forces at home equal pardyn's", static)
    check(f"{name}: open-loop forces track the trajectory over {HORIZON} s", tracking)
    if "run" in samples:
        check(f"{name}: the same forces do not track a model 0.1 % off in platform mass",
              wrong_model)
    if "error" in samples and samples["error"] >= CONVERGENCE_FLOOR:
        check(f"{name}: the tracking error is second order in the step", convergence)


def main() -> int:
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    pardyn, root, scratch = (Path(a) for a in sys.argv[1:])
    print(f"mujoco {mujoco.__version__}")
    for k, spec in enumerate(CASES):
        case(pardyn, root, scratch / f"case{k}", spec)
    return CHECKS.summary()


if __name__ == "__main__":
    sys.exit(main())
