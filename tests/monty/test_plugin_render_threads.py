"""Monty's MuJoCo renders run in the worker's own thread unless ``LP_NUM_THREADS`` says otherwise (docs/monty.md)."""

import subprocess
import sys

import pytest

RENDER = """
import os, rankorder.monty.run, mujoco
model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='0.1'/></worldbody></mujoco>")
mujoco.Renderer(model, 32, 32).render()
print(os.environ["LP_NUM_THREADS"], sum(open(f"/proc/self/task/{t}/comm").read().startswith("llvmpipe")
                                        for t in os.listdir("/proc/self/task")))
"""


@pytest.mark.parametrize("given, want", [(None, "0 0"), ("2", "2 2")])
def test_llvmpipe_starts_no_rasterizer_threads_unless_asked(given, want, child_env):
    env = child_env(MUJOCO_GL="egl")
    env.pop("LP_NUM_THREADS", None)
    if given is not None:
        env["LP_NUM_THREADS"] = given
    r = subprocess.run([sys.executable, "-c", RENDER], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr[-1500:]
    assert r.stdout.strip() == want
