"""The synthetic experiments on the spiking network (reference backend), at reduced trial counts."""

import numpy as np
import pytest

from rankorder.experiments import noise, traversal
from rankorder.experiments.common import Options


def test_traversal_on_the_network_matches_the_algorithm():
    r = traversal.run(Options(backend="numpy", trials=50, train=30))
    assert r["temporal_accuracy"] >= 0.95
    assert 0.35 <= r["dense_accuracy"] <= 0.65
    # measured over seeds 0-9 of this setup: 98.7 % +- 1.2 %; bound = mean - spread
    assert r["agreement_with_algorithm"] >= 0.975
    w = np.asarray(r["weights"])
    assert w.shape == (2, 3, 3) and not np.allclose(w[0], w[1])


def test_network_noise_rows_track_the_algorithm():
    opts = dict(trials=40, train=30)
    net = noise.run(Options(backend="numpy", **opts), sigmas=(0.0, 0.2), repeats=1)
    alg = noise.run(Options(**opts), sigmas=(0.0, 0.2), repeats=1)
    for a, b in zip(net["rows"], alg["rows"]):
        assert abs(a["temporal_accuracy"] - b["temporal_accuracy"]) <= 0.10
        assert "agreement_with_algorithm" in a
    assert net["rows"][0]["temporal_accuracy"] == 1.0


def test_network_refuses_the_absolute_reading():
    with pytest.raises(ValueError, match="relative-timing"):
        traversal.run(Options(backend="numpy", trials=2, train=2, timing="absolute"))


def test_network_agrees_when_contacts_arrive_at_irregular_times():
    """No contact clock: every interval times exp(N(0, 0.2)); measured over seeds 0-9: 98.6 % +- 1.1 %."""
    r = traversal.run(Options(backend="numpy", trials=50, train=30, onset_jitter=0.2))
    assert r["agreement_with_algorithm"] >= 0.975
    assert r["options"]["onset_jitter"] == 0.2


def test_every_packet_times_itself_and_releases_the_previous_one():
    """Irregular onsets: onset fires once per packet, one step after its first feature spike; the previous
    packet is replayed with its own rank steps, counted from the current packet's first spike."""
    from rankorder import backends
    from rankorder.traversal import traversal_network
    from rankorder import traversal as tv

    net = traversal_network(3, 2)
    x = np.array([[[0.9, 0.2, 0.15], [0.2, 0.8, 0.3], [0.15, 0.2, 0.9]]] * 2)
    onsets = np.array([[0.0, 0.021, 0.140], [0.0, 0.090, 0.113]])
    stim, steps = tv.test_stimulus(net, x, onsets)
    r = backends.get("numpy").compile(net).run(steps, stim)
    for b in range(2):
        on = r.spikes["onset"][r.spikes["onset"][:, 0] == b, 1]
        starts = np.rint(onsets[b] / net.dt).astype(int)
        assert on.tolist() == (starts + 2).tolist()
        prev = r.spikes["previous"][r.spikes["previous"][:, 0] == b]
        contacts = r.spikes["contacts"][r.spikes["contacts"][:, 0] == b]
        for t in (1, 2):  # packet t-1 replayed at packet t: previous(i) at start_t + rank step of i + 5
            want = {(int(k - starts[t - 1] + starts[t] + 5), int(i))
                    for _, k, i in contacts if starts[t - 1] <= k < starts[t - 1] + 11}
            got = {(int(k), int(i)) for _, k, i in prev if starts[t] <= k < starts[t] + 20}
            assert got == want


def _previous_spikes(r, trial=0):
    prev = r.spikes["previous"]
    return {(int(k), int(i)) for b, k, i in prev if b == trial}


def test_a_packet_is_held_whatever_the_interval_until_the_next_one_releases_it():
    """Latches that do not leak: a packet is replayed at the next one's onset after 0.5 s and after 1.2 s as after
    21 ms, with its own rank steps; onsets closer than 2 K - 1 = 21 steps are refused, naming the contact."""
    from rankorder import backends
    from rankorder import traversal as tv
    from rankorder.errors import RankorderError

    net = tv.traversal_network(3, 2)
    x = np.array([[[0.9, 0.2, 0.15], [0.2, 0.8, 0.3], [0.15, 0.2, 0.9]]] * 2)
    onsets = np.array([[0.0, 0.5, 1.7], [0.0, 0.021, 0.042]])
    stim, steps = tv.test_stimulus(net, x, onsets)
    r = backends.get("numpy").compile(net).run(steps, stim)
    for b in range(2):
        starts = np.rint(onsets[b] / net.dt).astype(int)
        contacts = r.spikes["contacts"][r.spikes["contacts"][:, 0] == b]
        want = {(int(k - starts[t - 1] + starts[t] + 5), int(i))
                for t in (1, 2) for _, k, i in contacts if starts[t - 1] <= k < starts[t - 1] + 11}
        assert _previous_spikes(r, b) == want  # nothing else: no spike while a packet is held
    with pytest.raises(RankorderError, match=r"^test traversal 1, contact 2 comes 0.02 s after contact 1; the "
                                             r"network needs at least 0.021 s between contacts"):
        tv.check_onsets(net, np.array([[0.0, 0.03, 0.06], [0.0, 0.03, 0.05]]), 2, "test traversal")


def test_forget_ends_a_training_traversal_without_a_replay():
    """In a learning run the traversals follow each other: ``forget`` releases the last packet's latches with
    ``previous`` muted, so each traversal replays its own packets 1 .. k-1 and nothing else."""
    from rankorder import backends
    from rankorder import traversal as tv
    from rankorder.errors import RankorderError

    net = tv.traversal_network(3, 2)
    x = np.array([[[0.9, 0.2, 0.15], [0.2, 0.8, 0.3], [0.15, 0.2, 0.9]], [[0.15, 0.2, 0.9], [0.2, 0.8, 0.3],
                                                                          [0.9, 0.2, 0.15]]])
    stim, steps = tv.training_stimulus(net, x)
    r = backends.get("numpy").compile(net).run(steps, stim, learning=True, bias=tv.teacher_bias(net, 0))
    p = tv.params_of(net)
    forget = np.nonzero(stim["forget"][0, :, 0])[0]
    assert len(forget) == 2
    assert {int(k) for _, k, _ in r.spikes["hold"]} >= {int(f) + 1 for f in forget}  # the set latches fired
    starts = np.nonzero(stim["contacts"][0].any(axis=1))[0]
    onsets = [int(k) for k in starts if not stim["contacts"][0, max(k - p.slots, 0):k].any()]
    assert len(onsets) == 6
    contacts = r.spikes["contacts"]
    want = {(int(k - onsets[t - 1] + onsets[t] + 5), int(i)) for t in (1, 2, 4, 5)
            for _, k, i in contacts if onsets[t - 1] <= k < onsets[t - 1] + 11}
    assert _previous_spikes(r) == want
    with pytest.raises(RankorderError, match=r"rest \(0.041 s\) must be at least 0.042 s"):
        tv.TraversalParams(3, 2, rest=0.041)  # 2 (K + 10) steps: the last packet settles, then forget
    assert tv.TraversalParams(3, 2, rest=0.042).rest_steps == 42


@pytest.mark.slow
@pytest.mark.parametrize("interval", [0.030, 0.300, 1.0])
def test_network_agrees_with_the_algorithm_at_any_fixed_interval(interval):
    """The experiment's size (50 training, 200 test traversals per object), seed 0: agreement at least 0.95 at
    every interval (benchmarks/jitter_agreement.py: 99.08 %, 99.83 %, 99.83 % over seeds 0-2)."""
    r = traversal.run(Options(backend="numpy", contact_interval=interval))
    assert r["agreement_with_algorithm"] >= 0.95
    assert r["options"]["contact_interval"] == interval
