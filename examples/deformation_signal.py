"""How strongly the endoscope image shows a pressing tool: the deformation signal, per look.

The robot scene at its home pose (view straight down, the camera at its nominal depth, fixed):
the right tool hovers 2 mm above the tissue, then presses (closed loop on the true contact
force, ramped at 2 mm/s) to each level and holds it. Each state is rendered in every look
(the physics is the same; looks are visual only) and the signal is the mean absolute pixel
change [DN of 255] against the hovering frame over the tissue pixels within 10 mm of the
contact, tool pixels (of either frame) masked by segmentation.

python examples/deformation_signal.py --json --strip docs/deformation_strip.png
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

import robot  # noqa: F401  (sets MUJOCO_GL=egl before mujoco loads)

LOOKS = ("reference", "endoscope")


def press_states(
    sim, ik, levels_n: list[float]
) -> tuple[list[tuple[float, np.ndarray]], np.ndarray]:
    """[(force_n, qpos)] for the hover state and each held level; the contact point [m]."""
    from robot.sim.scene import HomePose

    h = HomePose()
    left, view = np.array(h.tip_left_w), np.array(h.view_dir_w)
    right = np.array(h.tip_right_w, dtype=float)

    def go(z: float, steps: int) -> None:
        target = np.array([right[0], right[1], z])
        sim.set_solution(ik.solve(left, target, view, camera_depth_m=h.camera_depth_m))
        sim.step(steps)

    z = float(right[2])
    go(z, 100)  # settle at the hover pose
    states = [(0.0, sim.data.qpos.copy())]
    dz = 0.002 * 2 * sim.dt_s  # 2 mm/s, one IK solve every 2 steps
    for level in levels_n:
        while sim.contact_force("right").force_n < level:
            z -= dz
            go(z, 2)
        for _ in range(60):  # hold: proportional on depth, slew-limited
            err = level - sim.contact_force("right").force_n
            z -= float(np.clip(0.0005 * err, -dz, dz))
            go(z, 2)
        states.append((sim.contact_force("right").force_n, sim.data.qpos.copy()))
    tip = sim.data.site_xpos[sim.model.site("tip_right").id]
    top = sim.scene.config.tissue_centre_w_m[2] + sim.scene.config.tissue.radius_m
    return states, np.array([tip[0], tip[1], top])


def measure(look: str, states, contact_w: np.ndarray, size_px: int, radius_m: float):
    """(DeformationSignal, [RGB frames]) of `states` rendered in `look`."""
    import mujoco

    from robot.sim.look import load_look
    from robot.sim.render import EndoscopeRenderer
    from robot.sim.scene import SceneConfig, build_scene
    from robot.sim.visual_metrics import deformation_signal, near_point_mask

    scene = build_scene(SceneConfig(look=load_look(look)))
    m = scene.model
    d = mujoco.MjData(m)
    frames = []
    with EndoscopeRenderer(m, size_px) as r:
        for k, (force_n, qpos) in enumerate(states):
            d.qpos[:] = qpos
            mujoco.mj_forward(m, d)
            image = r.render(d, "endoscope").image
            seg = r.render_segmentation(d, "endoscope")
            if k == 0:
                region = near_point_mask(r, d, "endoscope", contact_w, radius_m)
            frames.append((force_n, image, seg))
    signal = deformation_signal(m, (frames[0][1], frames[0][2]), frames[1:], region, radius_m)
    return signal, [f[1] for f in frames], region


def strip(
    rows: dict[str, list[np.ndarray]],
    labels: list[str],
    centre_px: tuple[int, int],
    half_px: int,
) -> np.ndarray:
    """One row per look: crops of the hover frame and each level, side by side (RGB)."""
    import cv2

    out = []
    for name, images in rows.items():
        u, v = centre_px
        crops = []
        for img, label in zip(images, labels, strict=True):
            s = img.shape[0]
            u0, v0 = (
                min(max(u - half_px, 0), s - 2 * half_px),
                min(max(v - half_px, 0), s - 2 * half_px),
            )
            crop = np.ascontiguousarray(img[v0 : v0 + 2 * half_px, u0 : u0 + 2 * half_px])
            cv2.putText(
                crop, label, (6, 2 * half_px - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255,) * 3, 1
            )
            crops.append(crop)
        row = np.concatenate(crops, axis=1)
        cv2.putText(row, name, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1)
        out.append(row)
    return np.concatenate(out, axis=0)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=384, help="image size [px]")
    parser.add_argument("--levels", default="1,2,3,4", help="force levels [N], comma separated")
    parser.add_argument("--radius-mm", type=float, default=10.0, help="region around the contact")
    parser.add_argument("--strip", help="write the before/after PNG strip here")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    try:
        levels = [float(x) for x in args.levels.split(",") if x.strip()]
    except ValueError:
        print(f"--levels: comma-separated numbers, got {args.levels!r}", file=sys.stderr)
        return 2
    if not levels or not all(0.1 <= lv <= 5.0 for lv in levels):
        print(f"--levels: each in [0.1, 5] N, got {args.levels!r}", file=sys.stderr)
        return 2

    from robot.kinematics.model import load_model
    from robot.kinematics.rcm_ik import RcmIkSolver
    from robot.sim.optics import project_point
    from robot.sim.scene import HomePose
    from robot.sim.simulation import SimConfig, Simulation

    ik = RcmIkSolver(load_model())
    with Simulation(SimConfig(render_size_px=args.size)) as sim:
        states, contact_w = press_states(sim, ik, levels)
        T_cam = sim.renderer.T_world_camera(sim.data, "endoscope")
        lens_to_tissue_m = float(T_cam[2, 3] - contact_w[2])
        fovy = float(sim.model.cam_fovy[sim.model.camera("endoscope").id])
    radius_m = args.radius_mm / 1000.0
    results, images = {}, {}
    for look in LOOKS:
        signal, frames, _ = measure(look, states, contact_w, args.size, radius_m)
        results[look], images[look] = signal, frames
    ref, new = results["reference"].signal_dn, results["endoscope"].signal_dn
    out = {
        "size_px": args.size,
        "pose": (
            f"home: view straight down, camera {1e3 * HomePose().camera_depth_m:.0f} mm into "
            f"the port, {1e3 * lens_to_tissue_m:.0f} mm above the tissue; right tool at "
            f"({1e3 * contact_w[0]:.0f}, {1e3 * contact_w[1]:.0f}) mm"
        ),
        "radius_mm": args.radius_mm,
        "force_n": [round(f, 3) for f in results["endoscope"].force_n],
        "signal_reference_dn": [round(x, 3) for x in ref],
        "signal_endoscope_dn": [round(x, 3) for x in new],
        "ratio": [round(b / a, 3) if a > 0 else None for a, b in zip(ref, new, strict=True)],
        "pixels": list(results["endoscope"].pixels),
    }
    if args.strip:
        import cv2

        u, v = project_point(T_cam, fovy, args.size, (0.0, 0.0, 0.0), contact_w)
        half = max(16, args.size // 4)
        labels = ["hover"] + [f"{f:.1f} N" for f in results["endoscope"].force_n]
        png = strip(images, labels, (round(float(u)), round(float(v))), half)
        cv2.imwrite(args.strip, png[:, :, ::-1])
        out["strip"] = args.strip
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k}: {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
