"""The model's contracts live in its docstrings; docs/semantics.md quotes them, and the two are held equal here.

Each class below gives its discrete update as a literal block (``::``) in its docstring, and each field's
unit, range and precision as a ``#:`` note where the field is declared. docs/semantics.md must hold every
such block as a fenced code block, character for character, and every class's notes as a table
(:func:`field_table`), so editing one without the other fails.
"""

import inspect
import re
import textwrap
from pathlib import Path

import pytest

from rankorder.model import LIF, STDP, LatencyInput, Network, Projection, Readout, SpikeInput
from rankorder.model.projections import _Fields

SEMANTICS = Path(__file__).resolve().parents[2] / "docs" / "semantics.md"
STEPS = (LIF, Projection, STDP)  # the classes whose docstring gives one step's update
FIELDS = (LIF, LatencyInput, SpikeInput, Projection, STDP, Readout, Network)  # the classes whose fields carry notes
DECLARED_IN = {Projection: _Fields}  # Projection's fields, as dataclasses sees them, are declared there


def literal_blocks(doc: str) -> list[str]:
    """The reStructuredText literal blocks of a docstring: the indented lines after a line ending in ``::``."""
    lines = inspect.cleandoc(doc).splitlines()
    blocks = []
    for i, line in enumerate(lines):
        if not line.rstrip().endswith("::"):
            continue
        j = i + 1
        while j < len(lines) and not lines[j].strip():
            j += 1
        body = []
        while j < len(lines) and (not lines[j].strip() or lines[j].startswith(" ")):
            body.append(lines[j])
            j += 1
        blocks.append(textwrap.dedent("\n".join(body)).strip("\n"))
    return blocks


def fenced_blocks(markdown: str) -> list[str]:
    """Every fenced code block of a Markdown text, its common indentation removed."""
    return [textwrap.dedent(m.group(2)).strip("\n")
            for m in re.finditer(r"^([ \t]*)```[^\n]*\n(.*?)^\1```", markdown, re.S | re.M)]


def field_notes(cls) -> dict[str, str]:
    """Each field's ``#:`` note, as written above its declaration."""
    notes, pending = {}, []
    for line in inspect.getsource(DECLARED_IN.get(cls, cls)).splitlines():
        s = line.strip()
        if s.startswith("#:"):
            pending.append(s[2:].strip())
        elif pending:
            m = re.match(r"(\w+)\s*:", s)
            assert m, f"{cls.__name__}: a '#:' note is not followed by a field: {s!r}"
            notes[m.group(1)] = " ".join(pending)
            pending = []
    return notes


def field_table(cls) -> str:
    """The Markdown table docs/semantics.md holds for ``cls``: one row per field, its note (```x``` -> ``x``)."""
    rows = [f"| `{cls.__name__}` field | unit, range, precision |", "|---|---|"]
    rows += [f"| `{name}` | {note.replace('``', '`')} |" for name, note in field_notes(cls).items()]
    return "\n".join(rows)


@pytest.mark.parametrize("cls", STEPS, ids=lambda c: c.__name__)
def test_docs_quote_the_step_of(cls):
    (block,) = literal_blocks(cls.__doc__)
    assert block in fenced_blocks(SEMANTICS.read_text()), (
        f"docs/semantics.md must quote {cls.__name__}'s update as a fenced block, exactly:\n{block}")


@pytest.mark.parametrize("cls", FIELDS, ids=lambda c: c.__name__)
def test_every_field_has_a_note_and_docs_hold_the_table_of(cls):
    declared = [f.name for f in cls.__dataclass_fields__.values()]
    assert list(field_notes(cls)) == declared, f"{cls.__name__}: every field, in order, needs a '#:' note"
    table = field_table(cls)
    assert table in SEMANTICS.read_text(), f"docs/semantics.md must hold {cls.__name__}'s fields, exactly:\n{table}"


def test_a_changed_docstring_or_doc_is_caught():
    """The extractors are not vacuous: one character changed on either side breaks the match."""
    (block,) = literal_blocks(LIF.__doc__)
    text = SEMANTICS.read_text()
    assert block.count("\n") >= 6 and "v = v * (1 - dv) + u + bias" in block
    assert block.replace("v > vth", "v >= vth") not in fenced_blocks(text)
    edited = text.replace("s = v > vth", "s = v >= vth", 1)
    assert edited != text and block not in fenced_blocks(edited)
    assert field_table(LIF) not in text.replace("integer >= 1", "integer > 0", 1)
