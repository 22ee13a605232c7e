"""rankorder.strict_json: the one strict reader of rankorder's files and of both bundles' checks, at its bounds."""

import pytest

from rankorder.strict_json import RANKORDER_WORDS, json_nesting, strict_json


class Refused(Exception):
    pass


def _read(text, words=RANKORDER_WORDS):
    return strict_json(text, "f.json", Refused, 24, words)


def test_an_integer_of_the_most_digits_is_read_one_more_is_refused():
    assert _read("[" + "9" * 24 + ", -" + "9" * 24 + "]") == [10**24 - 1, -(10**24 - 1)]
    with pytest.raises(Refused, match=r"^f\.json: an integer of 25 digits \(at most 24\)$"):
        _read("-" + "9" * 25)


def test_the_callers_error_class_and_words():
    words = {**RANKORDER_WORDS, "duplicate": "{where}: {key!r} twice", "infinite": "{where}: {text} overflows"}
    with pytest.raises(Refused, match=r"^f\.json: 'a' twice$"):
        _read('{"a": 1, "a": 2}', words)
    with pytest.raises(Refused, match=r"^f\.json: -1e999 overflows$"):
        _read("[-1e999]", words)
    assert _read("[1e999]") == [float("inf")]  # without "infinite" in its words, a reader keeps Python's float
    with pytest.raises(Refused, match=r"^f\.json: NaN is not a JSON number"):
        _read("[NaN]")
    with pytest.raises(Refused, match=r"^f\.json is not valid JSON: Expecting value at line 1 column 2$"):
        _read("[")
    with pytest.raises(Refused, match=r"^f\.json: nested too deeply$"):
        _read("[" * 100000 + "]" * 100000)


def test_nesting_counts_brackets_outside_strings_only():
    assert json_nesting('{"a": ["[[[", {"b": [1]}]}') == 4
    assert json_nesting(r'["\"[[", [[]]]') == 3  # an escaped quote does not end the string
    assert json_nesting("") == 0
