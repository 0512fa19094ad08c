"""`silsim rcm-check`: sample the workspace, solve the RCM IK, verify every bound by FK.

Each sample draws both tip targets in the documented workspace box, a camera view direction
in its cone, a camera depth and a view roll; the closed-form solve is timed, then checked
independently with Pinocchio: FK of the shafts, RCMs and tips, the loop-closure residual from
the constraint models, and a Newton FK round trip from the solved rail positions.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import NamedTuple

import numpy as np

from robot.errors import InvalidArgument, RobotError
from robot.kinematics.clearance import shaft_clearance
from robot.kinematics.frames import point_line_distance, shaft_lines
from robot.kinematics.loop_closure import closure_residual
from robot.kinematics.model import ACTIVE_JOINTS, load_model
from robot.kinematics.platform import platform_fk
from robot.kinematics.rcm_ik import RcmIkConfig, RcmIkSolver
from robot.kinematics.workspace import Workspace

__all__ = ["BOUNDS", "Bound", "add_arguments", "main", "run_check"]


class Bound(NamedTuple):
    """One bound of the issue: `value <= limit` (or `>=` when `at_least`)."""

    limit: float
    at_least: bool = False


BOUNDS: dict[str, Bound] = {
    "rcm_error_left_max_m": Bound(1e-9),
    "rcm_error_right_max_m": Bound(1e-9),
    "rcm_error_camera_max_m": Bound(1e-7),
    "loop_closure_residual_max_m": Bound(1e-9),
    "fk_ik_roundtrip_max_m": Bound(1e-9),
    "tip_error_max_m": Bound(1e-6),
    "ik_success_rate": Bound(0.99, at_least=True),
    "port_margin_min_m": Bound(0.0, at_least=True),
    "ik_solve_us_median": Bound(200.0),
}


def run_check(samples: int, seed: int, workspace: Workspace | None = None) -> dict:
    """Sample, solve, verify; returns the JSON-ready report (figures + bounds)."""
    ws = workspace or Workspace()
    robot = load_model()
    config = RcmIkConfig(port_radius_m=ws.port_radius_m)
    solver = RcmIkSolver(robot, config)
    req = ws.sample(np.random.default_rng(seed), samples)
    for k in range(min(samples, 20)):  # warm caches before timing
        try:
            solver.solve(
                req.tip_left_w[k],
                req.tip_right_w[k],
                req.view_dir_w[k],
                req.camera_depth_m[k],
                req.view_roll_rad[k],
            )
        except RobotError:
            pass
    sides = ("left", "right", "camera")
    rcm_err = {s: [] for s in sides}
    tip_err, closure, roundtrip, margin, solve_s, view_err = [], [], [], [], [], []
    clearance = []
    failures: dict[str, int] = {}
    r_inst, r_cam = config.instrument_shaft_radius_m, config.camera_shaft_radius_m
    incision = np.zeros(3)
    for k in range(samples):
        t0 = time.perf_counter()
        try:
            sol = solver.solve(
                req.tip_left_w[k],
                req.tip_right_w[k],
                req.view_dir_w[k],
                req.camera_depth_m[k],
                req.view_roll_rad[k],
            )
        except RobotError as exc:
            key = type(exc).__name__ + (f"({exc.joint})" if hasattr(exc, "joint") else "")
            failures[key] = failures.get(key, 0) + 1
            continue
        solve_s.append(time.perf_counter() - t0)
        if set(sol.joint_targets) != set(ACTIVE_JOINTS):
            raise RobotError("joint targets do not name every active joint")
        lines = shaft_lines(robot, sol.q, incision)
        for s in sides:
            rcm_err[s].append(
                point_line_distance(lines.rcm_w[s], lines.shaft_point_w[s], lines.shaft_dir_w[s])
            )
        tip_err.append(
            max(
                float(np.linalg.norm(lines.tip_w["left"] - req.tip_left_w[k])),
                float(np.linalg.norm(lines.tip_w["right"] - req.tip_right_w[k])),
            )
        )
        view = req.view_dir_w[k] / np.linalg.norm(req.view_dir_w[k])
        view_err.append(float(np.linalg.norm(lines.shaft_dir_w["camera"] - view)))
        margin.append(
            ws.port_radius_m
            - max(
                float(np.linalg.norm(lines.rcm_w["left"] - incision)) + r_inst,
                float(np.linalg.norm(lines.rcm_w["right"] - incision)) + r_inst,
                rcm_err["camera"][-1] + r_cam,
            )
        )
        closure.append(closure_residual(robot, sol.q).max_m)
        clearance.append(shaft_clearance(robot, sol.q))
        fk = platform_fk(solver.legs, sol.q[solver.legs.q_idx_rail])
        # Round trip measured at the anchors: covers platform position and orientation.
        a_ik = solver.legs.anchor_p @ sol.T_world_platform[:3, :3].T + sol.T_world_platform[:3, 3]
        a_fk = solver.legs.anchor_p @ fk.T_world_platform[:3, :3].T + fk.T_world_platform[:3, 3]
        roundtrip.append(float(np.sqrt(((a_ik - a_fk) ** 2).sum(axis=1)).max()))
    solved = len(solve_s)

    def mx(values: list[float]) -> float | None:
        return float(np.max(values)) if values else None

    def mn(values: list[float]) -> float | None:
        return float(np.min(values)) if values else None

    def p99(values: list[float]) -> float | None:
        return float(np.percentile(values, 99)) if values else None

    us = np.asarray(solve_s) * 1e6
    report = {
        "samples": samples,
        "seed": seed,
        "solved": solved,
        "ik_success_rate": solved / samples if samples else 0.0,
        "failures": failures,
        "rcm_error_left_max_m": mx(rcm_err["left"]),
        "rcm_error_left_p99_m": p99(rcm_err["left"]),
        "rcm_error_right_max_m": mx(rcm_err["right"]),
        "rcm_error_right_p99_m": p99(rcm_err["right"]),
        "rcm_error_camera_max_m": mx(rcm_err["camera"]),
        "rcm_error_camera_p99_m": p99(rcm_err["camera"]),
        "port_margin_min_m": mn(margin),
        "loop_closure_residual_max_m": mx(closure),
        "fk_ik_roundtrip_max_m": mx(roundtrip),
        "tip_error_max_m": mx(tip_err),
        "view_dir_error_max": mx(view_err),
        # Information, not a bound of the issue: the IK lets shafts cross below the port.
        "shaft_clearance": {
            "camera_left_min_m": mn([c.camera_left_m for c in clearance]),
            "camera_right_min_m": mn([c.camera_right_m for c in clearance]),
            "left_right_min_m": mn([c.left_right_m for c in clearance]),
            "overlap_rate": (
                sum(c.min_m < 0.0 for c in clearance) / len(clearance) if clearance else None
            ),
        },
        "ik_solve_us": {
            "median": float(np.median(us)) if solved else None,
            "p95": float(np.percentile(us, 95)) if solved else None,
        },
        "workspace": {
            "site_centre_w_m": list(ws.site_centre_w_m),
            "box_size_m": list(ws.box_size_m),
            "view_cone_half_angle_rad": ws.view_cone_half_angle_rad,
            "camera_depth_m": [ws.camera_depth_min_m, ws.camera_depth_max_m],
            "view_roll_max_rad": ws.view_roll_max_rad,
            "port_radius_m": ws.port_radius_m,
            "handed": ws.handed,
        },
    }
    bounds = {}
    for name, bound in BOUNDS.items():
        value = report["ik_solve_us"]["median"] if name == "ik_solve_us_median" else report[name]
        ok = value is not None and (
            value >= bound.limit if bound.at_least else value <= bound.limit
        )
        bounds[name] = {
            "value": value,
            "limit": bound.limit,
            "kind": ">=" if bound.at_least else "<=",
            "ok": bool(ok),
        }
    report["bounds"] = bounds
    report["failed_bounds"] = [n for n, b in bounds.items() if not b["ok"]]
    report["ok"] = not report["failed_bounds"]
    return report


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--samples",
        type=int,
        default=1000,
        help="number of random workspace samples (default 1000)",
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument(
        "--collision-free",
        action="store_true",
        help="sample the shaft-collision-free workspace variant (camera tip at "
        "the incision, each tip on its own side) instead of the full one",
    )


def _g(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.3g}"


def _table(report: dict) -> str:
    lines = [
        f"rcm-check: {report['solved']}/{report['samples']} solved "
        f"(seed {report['seed']}), failures: {report['failures'] or 'none'}",
        f"ik_solve_us: median {report['ik_solve_us']['median']:.1f}, "
        f"p95 {report['ik_solve_us']['p95']:.1f}"
        if report["solved"]
        else "no solves",
        "shaft overlap (information, not a bound): {} of samples; min clearance [m] "
        "camera-left {}, camera-right {}, left-right {}".format(
            *(
                _g(report["shaft_clearance"][k])
                for k in (
                    "overlap_rate",
                    "camera_left_min_m",
                    "camera_right_min_m",
                    "left_right_min_m",
                )
            )
        ),
        f"{'bound':<30} {'value':>12} {'':2} {'limit':>10}  ok",
    ]
    for name, b in report["bounds"].items():
        value = "n/a" if b["value"] is None else f"{b['value']:.3g}"
        lines.append(
            f"{name:<30} {value:>12} {b['kind']:2} {b['limit']:>10.3g}  "
            f"{'yes' if b['ok'] else 'NO'}"
        )
    lines.append(
        "all bounds hold" if report["ok"] else f"FAILED: {', '.join(report['failed_bounds'])}"
    )
    return "\n".join(lines)


def main(args: argparse.Namespace) -> int:
    if args.samples < 1:
        raise InvalidArgument("--samples", args.samples, "must be >= 1")
    if args.seed < 0:  # numpy seeds are non-negative
        raise InvalidArgument("--seed", args.seed, "must be >= 0")
    workspace = Workspace.collision_free() if args.collision_free else Workspace()
    report = run_check(args.samples, args.seed, workspace)
    if args.json:
        print(json.dumps(report))
    else:
        print(_table(report))
    sys.stdout.flush()
    return 0 if report["ok"] else 1
