import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rankorder.algorithm import LatencyDecoder, SpikeEncoder, arrival_time

vectors = arrays(float, st.integers(1, 12), elements=st.floats(0, 1, allow_nan=False, width=32))


def test_paper_example_section_5_2():
    packet = SpikeEncoder().encode([0.2, 0.9, 0.1, 0.7])
    assert list(packet) == [1, 3, 0]  # 0.1 is not > 0.1: silent
    assert packet[1] == 0.0
    assert packet[3] == pytest.approx(0.00333, abs=1e-5)
    assert packet[0] == pytest.approx(0.00667, abs=1e-5)


def test_ties_break_by_neuron_index():
    assert list(SpikeEncoder().encode([0.5, 0.2, 0.5, 0.5])) == [0, 2, 3, 1]


def test_silent_packet_and_arrival_time():
    assert SpikeEncoder().encode([0.1, 0.05, 0.0]) == {}
    assert arrival_time({}) is None
    assert arrival_time({2: 0.004, 0: 0.001}) == 0.001


@given(vectors)
def test_order_follows_activation(x):
    packet = SpikeEncoder().encode(x)
    vals = [x[i] for i in packet]
    assert vals == sorted(vals, reverse=True)
    times = list(packet.values())
    assert times == sorted(times)
    assert all(0 <= t < 0.010 for t in times)


@given(vectors, st.randoms(use_true_random=False))
def test_permuting_inputs_permutes_packet(x, rnd):
    x = np.unique(x)  # distinct values: no index tie-breaking involved
    perm = list(range(x.size))
    rnd.shuffle(perm)
    perm = np.array(perm)
    a = SpikeEncoder().encode(x)
    b = SpikeEncoder().encode(x[perm])
    assert {int(perm[i]): t for i, t in b.items()} == a


@given(vectors)
def test_silence_below_threshold(x):
    packet = SpikeEncoder().encode(x)
    assert set(packet) == {i for i, v in enumerate(x) if v > 0.1}


@settings(max_examples=30)
@given(arrays(float, st.tuples(st.integers(1, 4), st.integers(1, 6)), elements=st.floats(0, 1, width=32)))
def test_vectorised_times_equal_dict_packets(x):
    enc = SpikeEncoder()
    times = enc.encode_times(x)
    for row, t in zip(x, times):
        packet = enc.encode(row)
        assert {i: v for i, v in enumerate(t) if not np.isnan(v)} == pytest.approx(packet)


@pytest.mark.parametrize("bad, fragment", [
    ([0.2, np.nan], "finite"), ([0.2, np.inf], "finite"), ([0.2, -0.5], "non-negative"),
    ([[0.1, 0.2]], "dimension"), ([], "empty"), ("abc", "numeric"),
])
def test_bad_feature_vectors(bad, fragment):
    with pytest.raises(ValueError, match=fragment) as e:
        SpikeEncoder().encode(bad)
    assert "feature_vector" in str(e.value)


def test_bad_encoder_parameters():
    with pytest.raises(ValueError, match="tau_base"):
        SpikeEncoder(tau_base=0)
    with pytest.raises(ValueError, match="sparsity_threshold"):
        SpikeEncoder(sparsity_threshold=-1)


def test_latency_decoder():
    d = LatencyDecoder(assumed_velocity=2.0).decode_displacement(0.5, np.pi / 2)
    assert d == pytest.approx([0.0, 1.0, 0.0], abs=1e-12)
    batch = LatencyDecoder().decode_displacement([0.1, 0.2], 0.0)
    assert batch.shape == (2, 3) and batch[:, 0] == pytest.approx([0.1, 0.2])
    with pytest.raises(ValueError, match="delta_t"):
        LatencyDecoder().decode_displacement(-1.0, 0.0)
    with pytest.raises(ValueError, match="assumed_velocity"):
        LatencyDecoder(0)


def test_the_models_latency_input_and_the_traversal_stimulus_follow_the_encoders_rule():
    """One rule (rankorder.latency) for all three: a latency input's threshold and tau_base, not the encoder's
    defaults, decide who fires and when."""
    from rankorder.model import LatencyInput, latency_raster
    from rankorder.traversal import test_stimulus, traversal_network

    x = np.array([[[0.25, 0.9, 0.35, 0.05, 0.6]] * 3])                # 0.25 is active at 0.1, silent at 0.3
    times = SpikeEncoder(0.02, 0.3).encode_times(x[0, 0])
    assert np.isnan(times[[0, 3]]).all() and np.allclose(times[[1, 4, 2]], [0.0, 0.02 / 3, 0.04 / 3])
    raster = latency_raster(LatencyInput("c", 5, contact_period=0.05, tau_base=0.02, threshold=0.3), x, 0.001)
    assert {(int(k), int(i)) for k, i in np.argwhere(raster[0, :50])} == {(0, 1), (7, 4), (13, 2)}
    net = traversal_network(5, 2, tau_base=0.02, contact_period=0.06)   # its input's threshold: 0.1
    stim, _ = test_stimulus(net, x)
    assert {(int(k), int(i)) for k, i in np.argwhere(stim["contacts"][0, :60])} == {(0, 1), (5, 4), (10, 2), (15, 0)}
