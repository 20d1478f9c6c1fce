"""Fuzzing what comes from outside: scenario documents (arbitrary text, mutated files, arbitrary
parsed tables) end in a Scenario or a one-line ScenarioError; the UART frame decoder takes any
byte stream without raising, finds every good frame and accounts for every byte."""

from __future__ import annotations

import tempfile
import tomllib
from pathlib import Path

from hypothesis import strategies as st

from drivers.telemetry import MAX_FRAME_PAYLOAD, encode_frame
from hil.faults import validate_fault
from hil.pc_link import FrameDecoder
from hil.scenario import Scenario, load_scenario, parse_scenario
from hil.schema import ScenarioError

from .fuzzing import quick_and_long
from .workload import DOCS

EXAMPLE = DOCS.read_text(encoding="utf-8").split("```toml\n", 1)[1].split("```", 1)[0]
LINES = EXAMPLE.splitlines()
KEYS = sorted({line.split("=")[0].strip() for line in LINES if "=" in line}
              | {"distance_m", "packets", "samples", "settle_s"})


def _load_text(text: str) -> None:
    """load_scenario on ``text`` gives a Scenario or a one-line ScenarioError, nothing else."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzz.toml"
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
        try:
            scenario = load_scenario(path, fault_schema=validate_fault)
        except ScenarioError as error:
            message = str(error)
            assert "\n" not in message and message.startswith(str(path))
        else:
            assert isinstance(scenario, Scenario)


def _arbitrary_text(text):
    _load_text(text)


_TEXT = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=300)
test_scenario_text, test_scenario_text_long = quick_and_long(text=_TEXT)(_arbitrary_text)


def _mutated_example(edits):
    lines = list(LINES)
    for kind, position, payload in edits:
        i = position % (len(lines) + 1)
        if kind == "drop" and lines:
            del lines[min(i, len(lines) - 1)]
        elif kind == "insert":
            lines.insert(i, payload)
        elif kind == "retype" and lines:
            line = lines[min(i, len(lines) - 1)]
            if "=" in line:
                key = line.split("=")[0].strip()
                lines[min(i, len(lines) - 1)] = f"{key} = {payload}"
        elif kind == "char" and lines:
            line = lines[min(i, len(lines) - 1)]
            cut = len(payload) % (len(line) + 1)
            lines[min(i, len(lines) - 1)] = line[:cut] + payload[:1] + line[cut + 1:]
    _load_text("\n".join(lines) + "\n")


_VALUES = st.one_of(st.integers(-10**6, 10**6).map(str), st.floats(allow_nan=True).map(repr),
                    st.sampled_from(["true", "false", "'x'", "[]", "[1, 2]", "nan", "inf",
                                     "-inf", "'uav'", "'adxl345'", "0x1E", "1e400", "{}"]))
_EDITS = st.lists(st.tuples(st.sampled_from(["drop", "insert", "retype", "char"]),
                            st.integers(0, 500),
                            st.one_of(_VALUES, st.builds(lambda k, v: f"{k} = {v}",
                                                         st.sampled_from(KEYS), _VALUES),
                                      st.sampled_from(["[[fault]]", "[[phase]]", "[radio]",
                                                       "[rig", "kind = 'uart.drop'"]))),
                  min_size=1, max_size=6)
test_mutated_example, test_mutated_example_long = quick_and_long(edits=_EDITS)(_mutated_example)


_LEAF = st.one_of(st.integers(-10**12, 10**12), st.floats(), st.booleans(),
                  st.text(max_size=12), st.sampled_from(KEYS))
_TOML_VALUE = st.recursive(_LEAF, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.sampled_from(KEYS), inner, max_size=4)),
    max_leaves=12)
_TABLE = st.dictionaries(st.sampled_from([*KEYS, "kind", "bus", "chip"]), _TOML_VALUE,
                         max_size=6)
_DOCUMENT = st.fixed_dictionaries({}, optional={
    "seed": _TOML_VALUE, "description": _TOML_VALUE, "rig": _TABLE, "radio": _TABLE,
    "calibration": _TABLE, "phase": st.one_of(st.lists(_TABLE, max_size=3), _TOML_VALUE),
    "fault": st.one_of(st.lists(st.one_of(_TABLE, _TOML_VALUE), max_size=4), _TOML_VALUE),
})


def _parsed_document(document):
    try:
        scenario = parse_scenario(document, "doc.toml", validate_fault)
    except ScenarioError as error:
        assert "\n" not in str(error) and str(error).startswith("doc.toml")
    else:
        assert len(scenario.faults) == len(document.get("fault", []))


test_parsed_documents, test_parsed_documents_long = quick_and_long(document=_DOCUMENT)(
    _parsed_document)


def test_the_example_itself_loads():
    data = tomllib.loads(EXAMPLE)
    assert len(parse_scenario(data, "example", validate_fault).faults) == len(data["fault"])


_PIECES = st.lists(st.one_of(
    st.builds(lambda seq, payload: ("frame", encode_frame(seq, payload)),
              st.integers(0, 0xFFFF), st.binary(max_size=MAX_FRAME_PAYLOAD)),
    st.binary(max_size=40).map(lambda junk: ("junk", junk)),
    st.sampled_from([("junk", b"\xaa"), ("junk", b"\xaa\x55"), ("junk", b"\xaa\x55\xff")]),
), max_size=20)
_CUTS = st.lists(st.integers(0, 4000), max_size=10)


def _decoder_property(pieces, cuts):
    stream = b"".join(piece for _, piece in pieces)
    sent = [piece for kind, piece in pieces if kind == "frame"]
    decoder = FrameDecoder()
    frames = []
    start = 0
    for cut in [*sorted(c % (len(stream) + 1) for c in cuts), len(stream)]:
        frames += decoder.feed(stream[start:cut])
        start = cut
    frames += decoder.flush()
    assert decoder.frame_bytes + decoder.skipped_bytes + decoder.truncated_bytes == len(stream)
    assert decoder.pending_bytes == 0
    found = iter(encode_frame(f.seq, f.payload) for f in frames)
    assert all(any(frame == got for got in found) for frame in sent)  # in order, none missed
    whole = FrameDecoder()
    assert whole.feed(stream) + whole.flush() == frames  # chunking changes nothing


test_frame_decoder, test_frame_decoder_long = quick_and_long(pieces=_PIECES, cuts=_CUTS)(
    _decoder_property)
