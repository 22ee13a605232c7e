"""Each population's voltage scale: the least power of two s that brings the alpha bound (alpha_bound.py) within
sPyNNaker's s16.15 range (limits.SPYNNAKER_RANGES), the export's translation then dividing every voltage by s.
"""

from __future__ import annotations

import math

import numpy as np

from rankorder.deploy.spinnaker.alpha_bound import alpha_bounds, voltage_need
from rankorder.deploy.spinnaker.limits import SPYNNAKER_RANGES


def voltage_scales(data: dict) -> dict[str, float]:
    """Per population, the least power of two s for which the alpha bound of ``data`` (translated at s = 1) / s
    fits s16.15 (every voltage of the bound scales by 1 / s: translation.V_SCALE). 1 where it fits already, and
    where no s can make it fit (a current itself outside s16.15, or cm s beyond it): check_alpha then refuses
    the population with its unscaled numbers."""
    top = SPYNNAKER_RANGES["max_abs_parameter"]
    need: dict[str, float] = {}
    current: dict[str, float] = {}
    for b in alpha_bounds(data):
        name = b["population"]
        need[name] = max(need.get(name, 0.0), voltage_need(b))
        current[name] = max(current.get(name, 0.0), b["largest_current"]["nA"])
    out = {}
    for p in data["populations"]:
        name, w = p["name"], need[p["name"]]
        s = 1.0 if w < top else 2.0 ** (math.floor(math.log2(w / top)) + 1)
        if current[name] >= top or s * float(np.max(np.abs(p["params"]["cm"]))) >= top:
            s = 1.0
        out[name] = s
    return out
