"""Loihi 2 number formats as Lava 0.10's fixed-point process models use them (docs/deploy.md).

Sources (lava-nc 0.10.0): ``lava/proc/lif/models.py`` (AbstractPyLifModelFixed,
PyLifModelBitAcc), ``lava/proc/dense/models.py`` (PyDenseModelBitAcc),
``lava/utils/weightutils.py`` (clip_weights), ``lava/magma/core/learning/constants.py``.

``FIELDS`` holds each format once, as (bits, signed, lo, hi, what): the quantiser, the
fixed-point reference, the resource estimate (``rankorder.deploy.loihi2.limits``) and the
bundle's checks (written into ``load_bundle.py`` at export) all read it. ``bits`` is the
field's width; a weight mantissa's sign is not stored in its bits but in the projection's
sign mode, so its range is +-(2**bits - 1).
"""

from typing import NamedTuple


class Field(NamedTuple):
    bits: int
    signed: bool
    lo: int
    hi: int
    what: str


def _u(bits: int, what: str, lo: int = 0) -> Field:
    return Field(bits, False, lo, (1 << bits) - 1, what)


FIELDS = {
    "du": _u(12, "the 12-bit decay du"),      # u decays by (du + 1) / 4096
    "dv": _u(12, "the 12-bit decay dv"),      # v decays by dv / 4096
    "vth": _u(17, "the 17-bit threshold (24-bit state after << 6)"),
    "bias_mant": Field(13, True, -(1 << 12) + 1, (1 << 12) - 1, "the 13-bit bias mantissa"),
    "bias_exp": _u(3, "the 3-bit bias exponent"),   # bias = mant << exp
    "weights": Field(8, True, -(1 << 8) + 1, (1 << 8) - 1, "the 8-bit weight mantissa"),
    "learned_weights": _u(8, "the 8-bit weight mantissa"),  # LearningDense: sign_mode EXCITATORY
    "weight_exp": Field(4, True, -8, 7, "the weight exponent range"),
    # a projection delay d is DelayDense's delays = d - 1, 6 bit (PyDelayDenseModelBitAcc: 0..63)
    "delay": Field(6, False, 1, 1 << 6, "Loihi 2's delay range (steps)"),
    "trace_impulse": _u(7, "the 7-bit trace impulse"),
    "trace_tau": _u(8, "the 8-bit trace decay", lo=1),
    "dw_mantissa": Field(4, True, -7, 7, "the 4-bit learning-rule mantissa"),
    "dw_exponent": Field(4, True, -7, 7, "the learning-rule exponent range"),
    "uv": Field(24, True, -(1 << 23) + 1, (1 << 23) - 1, "the 24-bit state u, v"),
    "act": Field(16, True, -(1 << 15) + 1, (1 << 15) - 1, "the 16-bit synaptic input per step"),
    "size": Field(21, False, 1, 1 << 20, "a population size"),  # a chip's 1M (Intel Loihi 2 brief, 2021)
    "reset_interval": Field(17, False, 1, 1 << 16, "LIFReset's reset interval"),  # the bundle's bound
    "rng_seed": _u(32, "a 32-bit learning seed"),
}

DECAY_BITS = FIELDS["du"].bits
DECAY_UNITY = 1 << DECAY_BITS
UV_BITS = FIELDS["uv"].bits          # u wraps, v saturates
VTH_BITS = FIELDS["vth"].bits        # left-shifted by VTH_SHIFT
VTH_SHIFT = 6
ACT_SHIFT = 6                        # synaptic input is left-shifted by 6 before it enters u
ACT_BITS = FIELDS["act"].bits
BIAS_MANT_BITS = FIELDS["bias_mant"].bits
BIAS_EXP_MAX = FIELDS["bias_exp"].hi
WEIGHT_BITS = FIELDS["weights"].bits  # magnitude, times 2**weight_exp
WEIGHT_EXP_RANGE = (FIELDS["weight_exp"].lo, FIELDS["weight_exp"].hi)
TRACE_BITS = FIELDS["trace_impulse"].bits
TRACE_TAU_BITS = FIELDS["trace_tau"].bits
DELAY_BITS = FIELDS["delay"].bits
DELAY_MAX = FIELDS["delay"].hi       # a projection's delay in steps: DelayDense delays = d - 1 <= 63

MAX_UV = FIELDS["uv"].hi
MAX_VTH = FIELDS["vth"].hi
MAX_ACT = FIELDS["act"].hi
MAX_BIAS_MANT = FIELDS["bias_mant"].hi
MAX_WEIGHT = FIELDS["weights"].hi
MAX_TRACE = FIELDS["trace_impulse"].hi
MAX_NEURONS = FIELDS["size"].hi
MAX_RESET_INTERVAL = FIELDS["reset_interval"].hi
