"""The per-arm verdicts on H1-H3 follow the numbers: direction, budget, and a paired test that objects do not carry."""

from rankorder.monty import summary, verdicts

OBJECTS = [f"o{i}" for i in range(10)]
LEVELS = [0.002, 0.005, 0.01]


def _episode(seed, rot, obj, right_from):
    """An episode whose most likely object is wrong until matching step ``right_from`` (None: never right)."""
    wrong = OBJECTS[(OBJECTS.index(obj) + 1) % len(OBJECTS)]
    mlh = [[0, wrong]] + ([[right_from, obj]] if right_from is not None else [])
    correct = right_from is not None
    return {"seed": seed, "rotation": rot, "object": obj, "correct": correct, "mlh": mlh,
            "result": "correct" if correct else "confused", "matching_steps": 20, "monty_steps": 200,
            "rotation_error_deg": 10.0, "goals_attempted": 0, "goals_achieved": 0}


def _arm(rule, seeds=3, rotations=10):
    """Episodes over seeds x rotations x objects; ``rule(seed, rot, obj) -> right_from``."""
    return [_episode(s, r, o, rule(s, r, o)) for s in range(seeds) for r in range(rotations) for o in OBJECTS]


def _result(protocol: dict, sweep: dict | None = None):
    """summarise() over fake task records: ``protocol[arm]`` episodes, ``sweep[(level, arm)]`` seed-0 episodes."""
    todo, records = [], {}

    def add(group, arm, eps):
        d = f"{group}/{arm}"
        todo.append({"dir": d, "kind": "eval", "group": group, "arm": arm})
        records[d] = {"episodes": eps, "cpu_s": float(len(eps))}

    for arm, eps in protocol.items():
        add("protocol", arm, eps)
    for (level, arm), eps in (sweep or {}).items():
        add(f"noise{level}", arm, eps)
    spec = {"arms": list(protocol), "noise_levels": LEVELS, "noise_standard": LEVELS[0], "objects": OBJECTS}
    return summary.summarise(spec, todo, records)


def stock_rule(s, r, o):
    return 6 if r % 2 == 0 else None          # right on half the rotations, from step 6


def test_identical_arm_is_no_difference_and_a_small_budget_is_no_evidence():
    v = _result({"stock": _arm(stock_rule), "packet": _arm(stock_rule)})["verdicts"]["packet"]
    assert v["H3"]["verdict"] == "no difference detected"
    assert v["H1"]["verdict"] == "no difference detected"
    assert v["H2"]["verdict"] == "no evidence at this budget"          # no sweep was run
    small = _result({"stock": _arm(stock_rule, seeds=1), "packet": _arm(lambda *a: 2, seeds=1)})["verdicts"]["packet"]
    assert small["H3"]["verdict"] == small["H1"]["verdict"] == "no evidence at this budget"
    assert "100 episodes" in small["H3"]["basis"]


def test_direction_of_a_clear_difference():
    better = _result({"stock": _arm(stock_rule), "packet": _arm(lambda s, r, o: 2)})["verdicts"]["packet"]
    assert better["H3"]["verdict"] == "supports" and better["H1"]["verdict"] == "supports"
    worse = _result({"stock": _arm(lambda s, r, o: 2), "packet": _arm(stock_rule)})["verdicts"]["packet"]
    assert worse["H3"]["verdict"] == "against"
    slower = _result({"stock": _arm(lambda s, r, o: 2), "packet": _arm(lambda s, r, o: 7)})["verdicts"]["packet"]
    assert slower["H1"]["verdict"] == "against" and "+5" in slower["H1"]["basis"]
    assert slower["H3"]["verdict"] == "no difference detected"        # both right everywhere at the end


def test_a_paired_difference_that_one_object_carries_is_not_a_verdict():
    lucky = _arm(lambda s, r, o: 6 if (o == "o0" or r % 2 == 0) else None)   # better only on o0
    v = _result({"stock": _arm(stock_rule), "packet": lucky})["verdicts"]["packet"]
    assert v["H3"]["verdict"] == "paired test only: not over objects"


def test_h2_compares_the_drop_under_noise_with_stock():
    def sweep(high_rule_arm):
        out = {}
        for level in LEVELS[1:]:
            out[(level, "stock")] = _arm(stock_rule if level < LEVELS[-1] else (lambda s, r, o: None), seeds=1)
            out[(level, "packet")] = _arm(stock_rule if level < LEVELS[-1] else high_rule_arm, seeds=1)
        return out

    protocol = {"stock": _arm(stock_rule), "packet": _arm(stock_rule)}
    robust = _result(protocol, sweep(stock_rule))["verdicts"]["packet"]["H2"]          # packet keeps its accuracy
    assert robust["verdict"] == "supports" and "-50.0 points" in robust["basis"]
    fragile = _result(protocol, sweep(lambda s, r, o: None))["verdicts"]["packet"]["H2"]
    assert fragile["verdict"] == "no difference detected"
    missing = {k: v for k, v in sweep(stock_rule).items() if k[0] != LEVELS[1]}
    assert _result(protocol, missing)["verdicts"]["packet"]["H2"]["verdict"] == "no evidence at this budget"


def test_h2_a_smaller_drop_from_below_stock_is_not_support_nor_a_larger_one_from_above_against():
    quarter = lambda s, r, o: 6 if r % 4 == 0 else None  # noqa: E731  (right on rotations 0, 4 and 8: 30 %)
    sweep = {(lv, n): _arm(rule, seeds=1) for lv in LEVELS[1:] for n, rule in
             (("stock", stock_rule if lv < LEVELS[-1] else (lambda s, r, o: None)), ("packet", quarter))}
    low = _result({"stock": _arm(stock_rule), "packet": _arm(quarter)}, sweep)["verdicts"]["packet"]["H2"]
    assert low["verdict"] == "smaller drop, from a lower start"      # drops 0 of 30 points, stock 50 of 50
    assert "-50.0 points" in low["basis"] and "at 0.002 m, arm - stock -20.0 points" in low["basis"]
    # the reverse: above stock at the lowest noise, at stock's level at the highest
    sweep = {(lv, n): _arm(rule, seeds=1) for lv in LEVELS[1:] for n, rule in
             (("stock", quarter), ("packet", stock_rule if lv < LEVELS[-1] else quarter))}
    high = _result({"stock": _arm(quarter), "packet": _arm(stock_rule)}, sweep)["verdicts"]["packet"]["H2"]
    assert high["verdict"] == "larger drop, from a higher start"
    # from the same start, the same drops keep their plain words
    sweep = {(lv, n): _arm(rule, seeds=1) for lv in LEVELS[1:] for n, rule in
             (("stock", stock_rule if lv < LEVELS[-1] else (lambda s, r, o: None)), ("packet", stock_rule))}
    same = _result({"stock": _arm(stock_rule), "packet": _arm(stock_rule)}, sweep)["verdicts"]["packet"]["H2"]
    assert same["verdict"] == "supports"


def test_the_docs_block_shows_every_verdict():
    result = _result({"stock": _arm(stock_rule), "packet": _arm(lambda s, r, o: 2)})
    text = verdicts.table(result["verdicts"])
    assert text.count("**supports**") == 2 and "| packet |" in text


def test_each_arm_is_paired_with_its_parent_the_arm_its_one_change_is_made_on():
    plus_one = lambda s, r, o: 6 if r % 2 == 0 or o == "o0" else None  # noqa: E731  (right on o0 at every rotation)
    result = _result({"stock": _arm(stock_rule), "packet": _arm(plus_one), "packet-stdp": _arm(plus_one),
                      "latency": _arm(lambda s, r, o: None)})
    arms = result["arms"]
    assert "paired_vs_parent" not in arms["stock"]
    assert arms["packet"]["paired_vs_parent"]["parent"] == "stock"
    pv = arms["packet-stdp"]["paired_vs_parent"]         # identical to its parent: no discordant pair at all
    assert pv["parent"] == "packet" and (pv["arm_only"], pv["parent_only"], pv["p"], pv["difference"]) == (0, 0, 1.0, 0.0)
    assert arms["packet-stdp"]["paired_vs_stock"]["arm_only"] == 15          # o0's odd rotations, 3 seeds
    lat = arms["latency"]["paired_vs_parent"]
    assert lat["parent"] == "stock" and (lat["arm_only"], lat["parent_only"]) == (0, 150)
    assert lat["difference"] == -0.5 and lat["difference_ci95_objects"] == [-0.5, -0.5]
    result["spec"].update(train_rotations=6, exploration_steps=100, eval_rotations=10, seeds=3, max_eval_steps=50)
    table = summary.table(result)
    assert "| packet-stdp | evidence: normalised STDP alignment added to Monty's | packet | +0.0 |" in table
