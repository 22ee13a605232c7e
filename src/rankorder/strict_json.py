"""Strict JSON: no NaN or Infinity, no field twice in one object, no integer literal past a number of digits
(Python parses a long one in quadratic time), the nesting counted before parsing; each refusal one line, raised
as the caller's error class.

One reader for rankorder's own files (rankorder.io.parse_json) and for both bundles' own checks: the standard
library only, and the SpiNNaker bundle's run_spinnaker.py and the Loihi 2 bundle's load_bundle.py carry its code
(everything below this docstring, written into them at export: rankorder.deploy.standalone).
"""

import json
import re

#: the refusals' words, by reader: {where} names the file, {text} the literal refused, {digits} its digits
#: ({length}: its characters), {limit} the most digits, {key} a field given twice, {msg}, {line} and {column}
#: the parser's account of invalid JSON ({error}: all of it); "infinite" (where given) refuses a number
#: literal that overflows to infinity (1e999)
RANKORDER_WORDS = {
    "digits": "{where}: an integer of {digits} digits (at most {limit})",
    "constant": "{where}: {text} is not a JSON number (numbers must be finite)",
    "duplicate": "{where}: the field {key!r} appears twice in one object",
    "invalid": "{where} is not valid JSON: {msg} at line {line} column {column}",
    "deep": "{where}: nested too deeply",
}

_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"', re.S)
_BRACKET = re.compile(r"[\[\]{}]")


def json_nesting(text):
    """The deepest nesting of objects and lists in JSON ``text`` (brackets inside strings do not count)."""
    depth = top = 0
    for b in _BRACKET.findall(_STRING.sub("", text)):
        if b in "[{":
            depth += 1
            top = max(top, depth)
        else:
            depth -= 1
    return top


def strict_json(text, where, error, max_digits, words=RANKORDER_WORDS):
    """``text`` parsed as strict JSON; ``error(message)`` raised for the first thing refused, worded by ``words``
    (RANKORDER_WORDS, or a reader's own), ``where`` naming the file."""

    def integer(s):
        if len(s.lstrip("-")) > max_digits:
            raise error(words["digits"].format(where=where, digits=len(s.lstrip("-")), length=len(s),
                                               limit=max_digits))
        return int(s)

    def number(s):
        x = float(s)
        if x in (float("inf"), float("-inf")):
            raise error(words["infinite"].format(where=where, text=s))
        return x

    def constant(s):
        raise error(words["constant"].format(where=where, text=s))

    def pairs(items):
        d = {}
        for k, v in items:
            if k in d:
                raise error(words["duplicate"].format(where=where, key=k))
            d[k] = v
        return d

    try:
        return json.loads(text, parse_int=integer, parse_float=number if "infinite" in words else float,
                          parse_constant=constant, object_pairs_hook=pairs)
    except json.JSONDecodeError as e:
        raise error(words["invalid"].format(where=where, msg=e.msg, line=e.lineno, column=e.colno,
                                            error=e)) from None
    except RecursionError as e:
        raise error(words["deep"].format(where=where, error=e)) from None
