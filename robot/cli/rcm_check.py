"""`silsim rcm-check`: sample the workspace, solve the RCM IK, verify every bound by FK.

The requests are `--samples` random draws from the documented workspace plus its explicit
edges (every pair of box corners and edge midpoints seen from every extreme view, at both
extreme camera depths; `Workspace.boundary`). Each solve is timed, then checked
independently, from the IK's joint values alone: the platform pose from the six rail values
by Newton FK on the Pinocchio loop closures, the module joints from their values, then FK of
the tips, the shafts and the camera. Checked on that: the tip error; the RCM errors (each
proximal instrument shaft's distance from the RCM point the IK placed, the endoscope's from
the incision); the port margin where each shaft crosses the incision plane; the shaft
clearance along the full shafts (the URDF's collision capsules); both tips in the camera's
view. Also the loop-closure residual of the IK's configuration and the FK round trip.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from robot.errors import InvalidArgument, RobotError, ShaftCollision
from robot.geometry import GEOMETRY
from robot.kinematics.clearance import (
    PAIRS,
    SHAFT_CLEARANCE_MIN_M,
    shaft_capsules,
    shaft_clearance,
)
from robot.kinematics.frames import frame_poses, point_line_distance
from robot.kinematics.loop_closure import closure_residual
from robot.kinematics.model import ACTIVE_JOINTS, load_model
from robot.kinematics.platform import platform_fk
from robot.kinematics.rcm_ik import RcmIkConfig, RcmIkSolver, port_margin_m
from robot.kinematics.view import in_view
from robot.kinematics.workspace import Workspace, WorkspaceSamples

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
    "reachable_rate": Bound(0.99, at_least=True),
    "tips_in_view_rate": Bound(0.99, at_least=True),
    "shaft_clearance_min_m": Bound(SHAFT_CLEARANCE_MIN_M, at_least=True),
    "port_margin_min_m": Bound(0.0, at_least=True),
    "ik_solve_us_median": Bound(200.0),
}

_FRAMES = (
    "tip_left",
    "tip_right",
    "insert_link_left",
    "insert_link_right",
    "camera_shaft",
    "camera",
)


def _requests(samples: int, seed: int, ws: Workspace, boundary: bool) -> WorkspaceSamples:
    req = ws.sample(np.random.default_rng(seed), samples)
    return req.concat(ws.boundary()) if boundary else req


def run_check(
    samples: int, seed: int, workspace: Workspace | None = None, boundary: bool = True
) -> dict:
    """Sample (and, with `boundary`, add the explicit edge requests), solve, verify; returns
    the JSON-ready report (figures + bounds)."""
    ws = workspace or Workspace()
    robot = load_model()
    # The default solver rejects colliding solutions (ShaftCollision); the unchecked one
    # solves them anyway, so that their gaps are measured too.
    solver = RcmIkSolver(
        robot,
        RcmIkConfig(port_radius_m=ws.port_radius_m, min_shaft_clearance_m=SHAFT_CLEARANCE_MIN_M),
    )
    unchecked = RcmIkSolver(
        robot, RcmIkConfig(port_radius_m=ws.port_radius_m, min_shaft_clearance_m=None)
    )
    req = _requests(samples, seed, ws, boundary)
    n = len(req)

    def ask(s: RcmIkSolver, k: int):
        return s.solve(
            req.tip_left_w[k],
            req.tip_right_w[k],
            req.view_dir_w[k],
            req.camera_depth_m[k],
            req.view_roll_rad[k],
        )

    for k in range(min(n, 20)):  # warm caches before timing
        try:
            ask(solver, k)
        except RobotError:
            pass
    sides = ("left", "right", "camera")
    rcm_err = {s: [] for s in sides}
    tip_err, closure, roundtrip, margin, solve_s, view_err = [], [], [], [], [], []
    clearance, seen, offplane = [], [], []
    failures: dict[str, int] = {}
    solved = 0
    caps = {c.shaft: c.radius_m for c in shaft_capsules(robot)}
    r_tip = caps["left"]
    radii = np.array([caps["left"], caps["right"], caps["camera"]])
    module = [j for j in ACTIVE_JOINTS if not j.startswith("rail_")]
    q_module = [robot.q_index(j) for j in module]
    for k in range(n):
        t0 = time.perf_counter()
        try:
            sol = ask(solver, k)
            solve_s.append(time.perf_counter() - t0)
            solved += 1
        except ShaftCollision as exc:  # reachable, but the shafts would collide: measure it
            key = f"ShaftCollision({exc.pair})"
            failures[key] = failures.get(key, 0) + 1
            sol = ask(unchecked, k)
        except RobotError as exc:
            key = type(exc).__name__ + (f"({exc.joint})" if hasattr(exc, "joint") else "")
            failures[key] = failures.get(key, 0) + 1
            continue
        if set(sol.joint_targets) != set(ACTIVE_JOINTS):
            raise RobotError("joint targets do not name every active joint")
        # FK of the joint values alone: rails -> platform (Newton on the closures), modules.
        targets = sol.joint_targets
        fk = platform_fk(solver.legs, np.array([targets[f"rail_{i}"] for i in range(1, 7)]))
        q = fk.q.copy()
        for i, name in zip(q_module, module, strict=True):
            q[i] = targets[name]
        poses = frame_poses(robot, q, _FRAMES)
        point = {s: poses[f"insert_link_{s}"][:3, 3] for s in ("left", "right")}
        point["camera"] = poses["camera_shaft"][:3, 3]
        direction = {s: -poses[f"insert_link_{s}"][:3, 2] for s in ("left", "right")}
        direction["camera"] = -poses["camera_shaft"][:3, 2]
        rcm_ref = {"left": sol.diagnostics.rcm_w[0], "right": sol.diagnostics.rcm_w[1]}
        rcm_ref["camera"] = np.zeros(3)  # the incision
        for s in sides:
            rcm_err[s].append(point_line_distance(rcm_ref[s], point[s], direction[s]))
        offplane.append(float(np.abs(sol.diagnostics.rcm_w[:, 2]).max()))
        tips_fk = np.array([poses["tip_left"][:3, 3], poses["tip_right"][:3, 3]])
        tip_err.append(
            max(
                float(np.linalg.norm(tips_fk[0] - req.tip_left_w[k])),
                float(np.linalg.norm(tips_fk[1] - req.tip_right_w[k])),
            )
        )
        view = req.view_dir_w[k] / np.linalg.norm(req.view_dir_w[k])
        view_err.append(float(np.linalg.norm(direction["camera"] - view)))
        margin.append(
            port_margin_m(
                np.array([point[s] for s in sides]),
                np.array([direction[s] for s in sides]),
                radii,
                solver.config.port_radius_m,
            )
        )
        T_cam = poses["camera"]
        seen.append(bool(in_view((tips_fk - T_cam[:3, 3]) @ T_cam[:3, :3], r_tip).all()))
        closure.append(closure_residual(robot, sol.q).max_m)
        clearance.append(shaft_clearance(robot, q))
        # Round trip measured at the anchors: covers platform position and orientation.
        a_ik = solver.legs.anchor_p @ sol.T_world_platform[:3, :3].T + sol.T_world_platform[:3, 3]
        a_fk = solver.legs.anchor_p @ fk.T_world_platform[:3, :3].T + fk.T_world_platform[:3, 3]
        roundtrip.append(float(np.sqrt(((a_ik - a_fk) ** 2).sum(axis=1)).max()))
    reached = len(tip_err)

    def mx(values: list[float]) -> float | None:
        return float(np.max(values)) if values else None

    def mn(values: list[float]) -> float | None:
        return float(np.min(values)) if values else None

    def p99(values: list[float]) -> float | None:
        return float(np.percentile(values, 99)) if values else None

    def rate(count: float) -> float:
        return count / n if n else 0.0

    us = np.asarray(solve_s) * 1e6
    gaps = np.array([tuple(c) for c in clearance]).reshape(-1, len(PAIRS))
    worst = gaps.min(axis=1) if len(gaps) else np.zeros(0)
    shaft = {f"{p}_min_m": mn(gaps[:, i].tolist()) for i, p in enumerate(PAIRS)}
    shaft.update(
        {
            "min_m": mn(worst.tolist()),
            "overlap_rate": float((worst < 0.0).mean()) if reached else None,
            "below_bound_rate": float((worst < SHAFT_CLEARANCE_MIN_M).mean()) if reached else None,
            "bound_m": SHAFT_CLEARANCE_MIN_M,
        }
    )
    report = {
        "samples": samples,
        "boundary_samples": n - samples,
        "evaluated": n,
        "seed": seed,
        "solved": solved,
        "ik_success_rate": rate(solved),
        "reachable_rate": rate(reached),
        "tips_in_view_rate": rate(sum(seen)),
        "failures": failures,
        "rcm_error_left_max_m": mx(rcm_err["left"]),
        "rcm_error_left_p99_m": p99(rcm_err["left"]),
        "rcm_error_right_max_m": mx(rcm_err["right"]),
        "rcm_error_right_p99_m": p99(rcm_err["right"]),
        "rcm_error_camera_max_m": mx(rcm_err["camera"]),
        "rcm_error_camera_p99_m": p99(rcm_err["camera"]),
        "rcm_off_incision_plane_max_m": mx(offplane),
        "port_margin_min_m": mn(margin),
        "loop_closure_residual_max_m": mx(closure),
        "fk_ik_roundtrip_max_m": mx(roundtrip),
        "tip_error_max_m": mx(tip_err),
        "view_dir_error_max": mx(view_err),
        "shaft_clearance": shaft,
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
            "tip_separation_min_m": ws.tip_separation_min_m,
            "tip_depth_difference_max_m": ws.tip_depth_difference_max_m,
            "port_radius_m": solver.config.port_radius_m,
            "camera_fovy_deg": GEOMETRY.camera_fovy_deg,
            "handed": ws.handed,
        },
    }
    value_of: dict[str, Callable[[dict], float | None]] = {
        "ik_solve_us_median": lambda r: r["ik_solve_us"]["median"],
        "shaft_clearance_min_m": lambda r: r["shaft_clearance"]["min_m"],
    }
    bounds = {}
    for name, bound in BOUNDS.items():
        value = value_of[name](report) if name in value_of else report[name]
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
        "--no-boundary",
        action="store_true",
        help="leave out the explicit edge requests (box corners and edge midpoints from every "
        "extreme view); by default they are checked too",
    )
    parser.add_argument(
        "--collision-free",
        action="store_true",
        help="sample the stricter handed variant (each tip in its own half of the box) "
        "instead of the documented workspace",
    )


def _g(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.3g}"


def _table(report: dict) -> str:
    lines = [
        f"rcm-check: {report['solved']}/{report['evaluated']} solved ({report['samples']} "
        f"random, seed {report['seed']}, + {report['boundary_samples']} on the workspace's "
        f"edges), failures: {report['failures'] or 'none'}",
        f"ik_solve_us: median {report['ik_solve_us']['median']:.1f}, "
        f"p95 {report['ik_solve_us']['p95']:.1f}"
        if report["solved"]
        else "no solves",
        "shafts (full length): overlap in {} of samples; min gap [m] "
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
    report = run_check(args.samples, args.seed, workspace, boundary=not args.no_boundary)
    if args.json:
        print(json.dumps(report))
    else:
        print(_table(report))
    sys.stdout.flush()
    return 0 if report["ok"] else 1
