"""Two roundings at their boundaries: sPyNNaker's ring-buffer shift (one more at an exact power of two)
(limits.py) and the least power-of-two voltage scale (voltage_scale.py)."""

import json
import os
import subprocess
import sys

import pytest

from rankorder.deploy import spinnaker
from rankorder.deploy.spinnaker import limits
from rankorder.deploy.spinnaker import voltage_scale as vs

#: a receptor's summed max weight W (nA) -> the shift sPyNNaker 7.4.1 chooses, range 0 .. just under 2^shift
#: (the numbers sPyNNaker's own get_ring_buffer_shifts gives, below)
SHIFTS = {0.0: 0, 0.5: 0, 1.0: 1, 1.5: 1, 2.0: 2, 3.0: 2, 3.999999: 2, 4.0: 3, 4.000001: 3, 1023.99: 10, 1024.0: 11,
          65535.0: 16, 65536.0: 17}


@pytest.mark.parametrize("w", list(SHIFTS))
def test_the_ring_buffer_shift_takes_one_more_at_an_exact_power_of_two(w):
    s = limits.ring_buffer_shift(w)
    assert s == SHIFTS[w]
    assert w < 2.0 ** s and (s == 0 or w >= 2.0 ** (s - 1))  # the least shift whose range holds W


OWN_SHIFTS = """import json, sys
import pyNN.spiNNaker as sim
sim.setup(timestep=1.0)
ws = json.loads(sys.argv[1])
pops = [sim.Population(1, sim.IF_curr_exp(), additional_parameters={"max_expected_summed_weight": [w, w]})
        for w in ws]
print(json.dumps([p._vertex.get_ring_buffer_shifts() for p in pops]))
sim.end()
"""


def test_the_shift_table_is_spynnakers_own(tmp_path):
    """sPyNNaker's PopulationVertex.get_ring_buffer_shifts on the same W (given as max_expected_summed_weight;
    nothing is run)."""
    pytest.importorskip("spynnaker")
    home = tmp_path / "home"
    home.mkdir()
    (home / ".spynnaker.cfg").write_text(spinnaker.CONFIG.replace("mode = Debug", "mode = Production"))
    ws = [w for w in SHIFTS if w > 0]
    p = subprocess.run([sys.executable, "-c", OWN_SHIFTS, json.dumps(ws)], cwd=tmp_path, capture_output=True,
                       text=True, timeout=600, env={**os.environ, "HOME": str(home)})
    assert p.returncode == 0, p.stderr[-2000:]
    theirs = json.loads(p.stdout.strip().splitlines()[-1])
    assert theirs == [[SHIFTS[w]] * 2 for w in ws]


TOP = limits.SPYNNAKER_RANGES["max_abs_parameter"]


def _scale(monkeypatch, need, cm=1.0, current=1.0):
    """voltage_scales of one population whose alpha bound (at s = 1) is ``need`` mV."""
    row = {"population": "p", "alpha_mV": need, "alpha_minus_v_mV": -need / 2, "largest_current": {"nA": current}}
    monkeypatch.setattr(vs, "alpha_bounds", lambda data: [row])
    return vs.voltage_scales({"populations": [{"name": "p", "params": {"cm": [cm, -cm / 2]}}]})["p"]


@pytest.mark.parametrize("ratio, s", [(0.5, 1), (0.999999, 1), (1.0, 2), (1.000001, 2), (1.5, 2), (2.0, 4), (3.0, 4),
                                      (4.0, 8), (5.0, 8), (1000.0, 1024)])
def test_the_voltage_scale_is_the_least_power_of_two_that_fits(monkeypatch, ratio, s):
    """The bound / s must be below 2^16 (s16.15), and s the least power of two for which it is: rounded down
    (floor(log2(bound / 2^16)) + 1), not up."""
    got = _scale(monkeypatch, ratio * TOP)
    assert got == s
    assert ratio * TOP / got < TOP and (got == 1 or ratio * TOP / (got / 2) >= TOP)


def test_no_scale_where_none_can_fit(monkeypatch):
    """A current outside s16.15 itself, or cm x s outside it: s = 1 (check_alpha then refuses, unscaled)."""
    assert _scale(monkeypatch, 3 * TOP, current=TOP) == 1
    assert _scale(monkeypatch, 3 * TOP, current=TOP * (1 - 1e-9)) == 4
    assert _scale(monkeypatch, 3 * TOP, cm=TOP / 4) == 1  # 4 x cm = 2^16: no longer s16.15
    assert _scale(monkeypatch, 3 * TOP, cm=TOP / 4 * (1 - 1e-9)) == 4
