"""The speed index of this machine: how fast it steps a fixed MuJoCo tissue probe scene.

Machines differ 2-3x in speed, so a wall-clock figure means little without the speed of the
machine it was taken on. The probe steps a 31 x 31 elastic shell (2 mm cells, 3 mm thick,
pinned at its edges) pressed by a ramped capsule probe, on one thread: the best of two runs of
`steps` steps. Reference: 80 steps/s = relative speed 1.0 (the machine the issues'
targets were set on). A textured mucosa would change nothing (rendering plays no part),
so the shell carries a builtin checker; `python3 -m teleop.realtime.speed_index` prints one
JSON line.
"""

from __future__ import annotations

import json
import time
from typing import NamedTuple

from teleop.realtime.errors import SpeedProbeError

__all__ = ["PROBE_XML", "REFERENCE_STEPS_PER_S", "SpeedIndex", "measure_speed_index"]

REFERENCE_STEPS_PER_S = 80.0

PROBE_XML = """\
<mujoco model="tissue_indent">
  <compiler autolimits="true"/>
  <option timestep="0.005" integrator="discrete" solver="CG" tolerance="1e-6"
      iterations="100"><flag refsafe="disable"/></option>
  <size memory="200M"/>
  <visual>
    <headlight active="1" ambient="0.15 0.15 0.15" diffuse="0.2 0.2 0.2" specular="0 0 0"/>
    <quality shadowsize="2048"/>
    <global offwidth="640" offheight="640"/>
    <map znear="0.01"/>
  </visual>
  <default><joint stiffness="5"/></default>
  <asset>
    <texture name="tissue" type="2d" builtin="checker" rgb1="0.8 0.5 0.5" rgb2="0.7 0.4 0.4"
        width="64" height="64"/>
    <material name="tissue" texture="tissue" texrepeat="1 1" specular="0.6" shininess="0.85"
        reflectance="0"/>
    <material name="steel" rgba="0.75 0.75 0.78 1" specular="0.9" shininess="0.9"/>
    <material name="sleeve" rgba="0.12 0.12 0.13 1" specular="0.3" shininess="0.3"/>
    <texture name="bg" type="2d" builtin="flat" rgb1="0.25 0.08 0.08" width="8" height="8"/>
    <material name="bg" rgba="0.35 0.12 0.12 1"/>
  </asset>
  <worldbody>
    <light name="scope" mode="fixed" pos="-0.0280 -0.0040 0.0260" dir="0.7570 0.2704 -0.5948"
        directional="false" cutoff="60" exponent="2"
           diffuse="1 0.95 0.9" specular="0.4 0.4 0.4" attenuation="1 0 0" castshadow="false"/>
    <camera name="endo" pos="-0.0280 -0.0100 0.0220"
        xyaxes="0.33634 -0.94174 0.00000 0.59152 0.21126 0.77813" fovy="70"/>
    <geom name="bg" type="plane" size="0.2 0.2 0.01" pos="0 0 -0.04" material="bg" contype="0"
        conaffinity="0"/>
    <flexcomp name="T" type="grid" dim="2" count="31 31 1" spacing="0.002 0.002 0.002"
        pos="0 0 0"
              radius="0.001" mass="0.010799999999999999" material="tissue">
      <contact condim="3" friction="0.3" solref="-1e6 -1e3" solimp="0.95 0.99 0.0005"
          selfcollide="none"/>
      <elasticity young="300000.0" poisson="0.45" damping="0.01"
          thickness="0.003" elastic2d="both"/>
      <pin gridrange="0 0 30 0"/>
      <pin gridrange="0 30 30 30"/>
      <pin gridrange="0 0 0 30"/>
      <pin gridrange="30 0 30 30"/>
    </flexcomp>
    <body name="tool" pos="0.0 0.0 0" gravcomp="1">
      <joint name="slide" type="slide" axis="0.34202 0.00000 0.93969" damping="5"
          armature="0.05" stiffness="0"/>
      <geom name="tip" type="capsule" fromto="0.0 0.0 0.004 0.03420 0.00000 0.09797"
            size="0.0025" material="steel" mass="0.05" condim="3" friction="0.3"/>
      <geom name="sleeve" type="cylinder" fromto="0.01026 0 0.03219 0.03420 0 0.09797"
            size="0.0027" material="sleeve" contype="0" conaffinity="0" mass="0"/>
    </body>
  </worldbody>
  <actuator>
    <position name="push" joint="slide" kp="5000.0" dampratio="1" ctrlrange="-0.03 0.03"/>
  </actuator>
  <sensor>
    <contact name="tipforce" geom1="tip" data="found force" reduce="netforce"/>
    <jointpos name="q" joint="slide"/>
  </sensor>
</mujoco>
"""


class SpeedIndex(NamedTuple):
    """probe_steps_per_s [1/s], relative_speed [-] (probe / 80), python_mops [1e6 adds/s]."""

    probe_steps_per_s: float
    reference_steps_per_s: float
    relative_speed: float
    python_mops: float
    mujoco: str


def measure_speed_index(steps: int = 400) -> SpeedIndex:
    """Step the probe scene (best of two runs of `steps`) and a pure-Python loop."""
    import mujoco

    if isinstance(steps, bool) or not isinstance(steps, int) or not 10 <= steps <= 100_000:
        raise SpeedProbeError(f"steps={steps!r}: valid is an integer in [10, 100000]")
    try:
        model = mujoco.MjModel.from_xml_string(PROBE_XML)
    except Exception as exc:  # MuJoCo raises ValueError for a model it cannot compile
        raise SpeedProbeError(f"the probe scene does not compile: {exc}") from exc
    data = mujoco.MjData(model)
    best = 0.0
    for _ in range(2):  # best of two: the first pays for cold caches
        mujoco.mj_resetData(model, data)
        t0 = time.perf_counter()
        for i in range(steps):
            data.ctrl[0] = -0.006 * min(1.0, i / steps)  # ramp the probe into the shell
            mujoco.mj_step(model, data)
        best = max(best, steps / (time.perf_counter() - t0))
    t0 = time.perf_counter()
    s = 0
    for i in range(3_000_000):
        s += i
    py_mops = 3.0 / (time.perf_counter() - t0)
    return SpeedIndex(
        round(best, 1),
        REFERENCE_STEPS_PER_S,
        round(best / REFERENCE_STEPS_PER_S, 3),
        round(py_mops, 2),
        mujoco.__version__,
    )


if __name__ == "__main__":
    print(json.dumps(measure_speed_index()._asdict()))
