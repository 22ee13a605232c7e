"""deploy/nir/encoding.py's TABLE: every row's reverse undoes its forward, and the export and import are its rows.

encode_lif and decode_lif run nothing but the rows, so a row that is wrong one way fails its round trip here;
docs/deploy.md's table is held to the rows.
"""

import dataclasses
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from rankorder.deploy.nir import encoding
from rankorder.deploy.nir.encoding import NO_DECAY, TABLE
from rankorder.errors import RankorderError
from rankorder.model import LIF

DEPLOY_MD = Path(__file__).resolve().parents[2] / "docs" / "deploy.md"
POPULATIONS = [LIF("mid", 3, du=0.3, dv=0.123456789, vth=0.9, bias=[0.1, -0.2, 0.3]),
               LIF("no_decay", 2, du=0.0, dv=0.0, vth=-0.5, bias=[0.25, 0.0]),
               LIF("no_memory", 2, du=1.0, dv=1.0, vth=1.7, bias=0.5),
               LIF("tiny", 1, du=2e-9, dv=0.999999, vth=3.0, bias=-1e-3)]
DTS = [0.001, 0.0001]
CUBALIF_FIELDS = {"tau_syn", "tau_mem", "r", "v_leak", "v_threshold", "v_reset", "w_in"}  # nir.CubaLIF's own


def model_value(population, row):
    return {"du": population.du, "dv": population.dv, "bias": population.bias, "vth": population.vth,
            "reset to 0": None}[row.model]


def node_of(fields):
    """A stand-in for a nir.CubaLIF node: decode_lif reads only its attributes."""
    return SimpleNamespace(**fields)


@pytest.mark.parametrize("dt", DTS)
@pytest.mark.parametrize("population", POPULATIONS, ids=lambda p: p.name)
@pytest.mark.parametrize("row", TABLE, ids=lambda r: r.model.replace(" ", "_"))
def test_row_round_trip(row, population, dt):
    written = row.to_nir(population, dt)
    assert set(written) == set(row.nir)
    for key, value in written.items():  # one finite value per neuron
        assert value.shape == (population.size,) and np.all(np.isfinite(value)), key
    fields = encoding.read_fields(node_of(encoding.encode_lif(population, dt)), "n", dt, cuba=True)
    back = row.from_nir(fields, dt, "n")
    want = model_value(population, row)
    if want is None:
        assert back == {}
    else:
        np.testing.assert_allclose(back[row.model], want, rtol=1e-12, atol=1e-15)
    factors = back.get("gain", ())
    if factors:  # a graph written here has no input gain
        np.testing.assert_allclose(factors[0] * factors[1], 1.0, rtol=1e-12)


def test_decay_zero_is_written_as_no_decay_and_read_back_as_zero():
    p = POPULATIONS[1]
    fields = encoding.encode_lif(p, 0.001)
    np.testing.assert_allclose(fields["tau_syn"], 0.001 / NO_DECAY)
    np.testing.assert_allclose(fields["tau_mem"], 0.001 / NO_DECAY)
    np.testing.assert_allclose(fields["v_leak"], p.bias / NO_DECAY)
    d = encoding.decode_lif(node_of(fields), "n", 0.001, cuba=True)
    assert d["du"] == 0.0 and d["dv"] == 0.0
    np.testing.assert_allclose(d["bias"], p.bias, rtol=1e-12)


def test_the_rows_write_every_cubalif_field_once():
    keys = [k for row in TABLE for k in row.nir]
    assert sorted(keys) == sorted(CUBALIF_FIELDS)
    nir = pytest.importorskip("nir")
    assert {f.name for f in dataclasses.fields(nir.CubaLIF)} - {"input_type", "output_type", "metadata"} \
        == CUBALIF_FIELDS
    assert set(encoding.encode_lif(POPULATIONS[0], 0.001)) == CUBALIF_FIELDS


@pytest.mark.parametrize("population", POPULATIONS, ids=lambda p: p.name)
def test_encode_and_decode_are_the_rows(population):
    dt = 0.001
    fields = encoding.encode_lif(population, dt)
    d = encoding.decode_lif(node_of(fields), "n", dt, cuba=True)
    assert d["size"] == population.size
    for row in TABLE:
        if row.model in d:
            np.testing.assert_allclose(d[row.model], model_value(population, row), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(d["gain"], 1.0, rtol=1e-12)


def test_the_reset_row_refuses_a_reset_other_than_zero():
    fields = encoding.encode_lif(POPULATIONS[0], 0.001)
    fields["v_reset"] = np.array([0.0, 0.5, 0.0])
    with pytest.raises(RankorderError, match=r"NIR node 'n': v_reset must be 0 .* got 0.5"):
        encoding.decode_lif(node_of(fields), "n", 0.001, cuba=True)


def test_a_foreign_gain_is_the_product_of_the_rows_factors():
    """w_in dt/tau_syn and r dt/tau_mem need not be 1 in a foreign graph: decode_lif multiplies them."""
    dt = 0.001
    node = node_of(dict(tau_syn=np.full(2, 0.005), tau_mem=np.full(2, 0.02), w_in=np.array([2.0, 0.5]),
                        r=np.full(2, 3.0), v_leak=np.array([0.0, 0.4]), v_threshold=np.ones(2), v_reset=np.zeros(2)))
    d = encoding.decode_lif(node, "n", dt, cuba=True)
    assert d["du"] == pytest.approx(0.2) and d["dv"] == pytest.approx(0.05)
    np.testing.assert_allclose(d["gain"], np.array([2.0, 0.5]) * 0.2 * 3.0 * 0.05)
    np.testing.assert_allclose(d["bias"], [0.0, 0.4 * 0.05])


def table_markdown() -> str:
    """docs/deploy.md's NIR table, from TABLE."""
    lines = ["| model | NIR CubaLIF fields | how |", "|---|---|---|"]
    lines += [f"| `{r.model}` | {', '.join(f'`{k}`' for k in r.nir)} | {r.how} |" for r in TABLE]
    return "\n".join(lines)


def test_docs_table_is_the_table():
    table = table_markdown()
    assert table in DEPLOY_MD.read_text(), f"docs/deploy.md's NIR table must be, exactly:\n{table}"
