"""Loihi 2: quantisation to Lava's fixed-point formats, hardware limits, and the deployment bundle."""

from rankorder.fixed_point.quantise import Quantised, quantise

__all__ = ["Quantised", "quantise", "export"]


def export(network, out, source=None, training=None):
    from rankorder.deploy.loihi2.bundle import export as _export

    return _export(network, out, source=source, training=training)
