"""The rank-order packet of a Monty patch (rankorder.monty.features)."""

import numpy as np

from rankorder.algorithm import SpikeEncoder
from rankorder.monty import features as F


def test_activations_lie_in_unit_interval_and_are_pose_invariant():
    rng = np.random.default_rng(0)
    for _ in range(200):
        pc = rng.normal(0, 80, 2)
        pc_log = np.sign(pc) * np.log(1 + np.abs(pc))
        hsv = rng.uniform(0, 1, 3)
        x = F.patch_vector(pc, pc_log, hsv)
        assert x.shape == (len(F.NEURONS),) and np.all((0 <= x) & (x <= 1))
        # the order in which Monty lists the two curvatures does not matter to shape and curvedness
        y = F.patch_vector(pc[::-1], pc_log, hsv)
        assert np.allclose(x[4:6], y[4:6])


def test_brightness_does_not_reach_the_packet_and_grey_leaves_colour_silent():
    rng = np.random.default_rng(4)
    colour = [F.NEURONS.index(n) for n in ("red", "green", "blue")]
    for _ in range(50):
        pc = rng.normal(0, 80, 2)
        pc_log = np.sign(pc) * np.log(1 + np.abs(pc))
        h, s = rng.uniform(0, 1, 2)
        lit, shaded = F.patch_vector(pc, pc_log, [h, s, 0.9]), F.patch_vector(pc, pc_log, [h, s, 0.2])
        assert np.array_equal(lit, shaded)  # Monty's light is fixed in the world: value is left out
        assert np.all(F.patch_vector(pc, pc_log, [h, 0.0, 0.7])[colour] == 0)
    red = F.patch_vector([0.0, 0.0], [0.0, 0.0], [0.0, 1.0, 0.5])
    assert red[F.NEURONS.index("red")] == 1.0 and red[F.NEURONS.index("green")] == 0.0


def test_convex_and_concave_are_different_neurons():
    convex = F.patch_vector([50.0, 40.0], [3.9, 3.7], [0, 0, 0.5])
    concave = F.patch_vector([-50.0, -40.0], [-3.9, -3.7], [0, 0, 0.5])
    assert convex[0] > 0 and convex[1] == 0 and concave[1] > 0 and concave[0] == 0
    assert convex[4] > 0.5 > concave[4]  # shape index: cap vs cup


def test_packet_is_the_papers_encoder_with_silent_neurons_last():
    x = np.array([0.9, 0.05, 0.3, 0.7, 0.0, 0.5, 0.2, 0.11, 0.0])
    times = F.packet(x)
    ref = SpikeEncoder(0.010, 0.1).encode(x)
    for i, t in ref.items():
        assert np.isclose(times[i], t)
    silent = [i for i in range(len(x)) if i not in ref]
    assert np.all(times[silent] == F.TAU_BASE) and np.all(times[list(ref)] < F.TAU_BASE)
    back = F.silent_as_nan(times)
    assert np.all(np.isnan(back[silent])) and np.allclose(back[list(ref)], times[list(ref)])
    # strongest first
    assert np.argmin(times) == 0


def test_plugin_imports_nothing_of_the_python_3_10_side(child_env):
    import subprocess
    import sys

    code = ("import sys, rankorder.monty.learning, rankorder.monty.sensor, rankorder.monty.benchmark, "
            "rankorder.monty.run, rankorder.monty.experiments; "
            "bad = [m for m in sys.modules if m.split('.')[:2] in (['rankorder', 'backends'], ['rankorder', 'deploy'], "
            "['rankorder', 'experiments']) or m in ('lava', 'brian2', 'pyNN', 'nest', 'typer')]; print(bad)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, env=child_env())
    assert r.returncode == 0, r.stderr[-1000:]
    assert r.stdout.strip() == "[]"
