"""STDP on the reference's NumPy loop: one step of a plastic projection's traces and weights.

Lava's Loihi2FLearningRule in floating point with t_epoch = 1 (docs/semantics.md): ``x = x dx + s_pre``,
``y = y dy + s_post``, ``W = clip(W + A+ x (x) s_post - A- s_pre (x) y)``, then the mask. The compiled loop
(``_kernel.c``, step 4) does the same operations in the same order.
"""

from __future__ import annotations

import numpy as np


def start_traces(proj) -> None:
    """A learning run starts with both traces at zero (and not yet decaying)."""
    proj.x = np.zeros(proj.w.shape[0])
    proj.y = np.zeros(proj.w.shape[1])
    proj.x_live = proj.y_live = False


def stdp_step(proj, s_pre: np.ndarray, s_post: np.ndarray, pre_any: bool, post_any: bool) -> None:
    """One step of STDP on ``proj`` (delivery.Projection); ``s_pre``/``s_post`` are one trial's bool spikes.

    In place and restricted to the rows of pre spikes and columns of post spikes, the same operations as
    the rule above: with spikes in {0, 1}, ``x * 1 = x`` and ``A * 0 - ... = 0`` exactly; every other synapse
    would get ``W + 0.0`` and a clip that cannot act on a weight already within bounds. A trace that is still
    all zeros is not decayed.
    """
    rule = proj.plasticity
    if proj.x_live or pre_any:
        np.multiply(proj.x, proj.dx, out=proj.x)
        proj.x_live = True
    if proj.y_live or post_any:
        np.multiply(proj.y, proj.dy, out=proj.y)
        proj.y_live = True
    if not (pre_any or post_any):
        return
    rows = s_pre.nonzero()[0]
    cols = s_post.nonzero()[0]
    proj.x[rows] += 1.0
    proj.y[cols] += 1.0
    w = proj.w
    if not proj.clean:  # weights set from outside: the first update clips and masks them all, as written
        w += rule.A_plus * np.outer(proj.x, s_post.astype(float)) - rule.A_minus * np.outer(s_pre.astype(float),
                                                                                            proj.y)
        np.clip(w, rule.w_min, rule.w_max, out=w)
        w *= proj.mask
        proj.clean = True
        return
    old_rows = w[rows] if rows.size else None  # before any change of this step
    if cols.size:  # post spikes: W[i, j] += A+ x_i (rows of pre spikes are redone below)
        new_cols = w[:, cols]
        new_cols += (rule.A_plus * proj.x)[:, None]
        np.maximum(new_cols, rule.w_min, out=new_cols)
        np.minimum(new_cols, rule.w_max, out=new_cols)
        if not proj.full:
            new_cols *= proj.mask[:, cols]
        w[:, cols] = new_cols
    if old_rows is not None:  # pre spikes: W[i, j] += A+ x_i s_post_j - A- y_j
        new_rows = old_rows
        dw = (rule.A_plus * proj.x[rows])[:, None] * s_post
        dw -= rule.A_minus * proj.y
        new_rows += dw
        np.maximum(new_rows, rule.w_min, out=new_rows)
        np.minimum(new_rows, rule.w_max, out=new_rows)
        if not proj.full:
            new_rows *= proj.mask[rows]
        w[rows] = new_rows
