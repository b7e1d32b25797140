"""Fuzzing of the case loader and the command line: any file gives a case or one line of input error, exit 2,
nothing written."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from irb_drake.cli import main
from irb_drake.errors import InputError
from irb_drake.io.cases import case_from_dict, load_case_file
from tests.io.test_cases import GOOD

scalars = st.one_of(
    st.text(max_size=8),
    st.integers(-(2**63), 2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
)
values = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=7) | st.dictionaries(st.text(max_size=5), inner, max_size=3),
    max_leaves=10,
)


def toml_value(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf") if math.isinf(x) else repr(x)
    if isinstance(x, str):
        return '"' + "".join(c if c.isalnum() else f"\\u{ord(c):04x}" for c in x) + '"'
    if isinstance(x, list):
        return "[" + ", ".join(toml_value(v) for v in x) + "]"
    return "{" + ", ".join(f"{toml_value(k)} = {toml_value(v)}" for k, v in x.items()) + "}"


def toml_text(data: dict) -> str:
    lines, tables = [], []
    for key, value in data.items():
        (tables if isinstance(value, dict) else lines).append((key, value))
    out = [f"{toml_value(k)} = {toml_value(v)}" for k, v in lines]
    for key, table in tables:
        out.append(f"[{toml_value(key)}]")
        out += [f"{toml_value(k)} = {toml_value(v)}" for k, v in table.items()]
    return "\n".join(out) + "\n"


@st.composite
def mutated_cases(draw):
    data = {**GOOD, "ik": dict(GOOD["ik"])}
    for _ in range(draw(st.integers(1, 3))):
        tables = [t for t in (data, data.get("ik")) if isinstance(t, dict) and t]
        table = draw(st.sampled_from(tables))
        action = draw(st.sampled_from(["replace", "delete", "add"]))
        key = draw(st.sampled_from(sorted(table)))
        if action == "replace":
            table[key] = draw(values)
        elif action == "delete":
            del table[key]
        else:
            table[draw(st.text(min_size=1, max_size=6))] = draw(values)
    return data


@settings(max_examples=400)
@given(data=mutated_cases())
def test_the_loader_accepts_or_rejects_with_one_line_input_errors(data, tmp_path_factory):
    path = tmp_path_factory.mktemp("fuzz") / "case.toml"
    path.write_text(toml_text(data))
    try:
        case_from_dict(data)
        load_case_file(path)
    except InputError as err:
        assert "\n" not in str(err) and str(err).startswith(f"{err.field}: ")


@settings(max_examples=200)
@given(text=st.text(max_size=200) | st.binary(max_size=200))
def test_arbitrary_file_contents_give_input_errors(text, tmp_path_factory):
    path = tmp_path_factory.mktemp("fuzz") / "case.toml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8", "surrogatepass"))
    try:
        load_case_file(path)
    except InputError as err:
        assert "\n" not in str(err)


CASE_HEAD = b'name = "x"\nq0 = [0, 0.2, -1.5, 0, 0.1, 0]\n'


MALFORMED = [
    b"",
    b"\x00\x01\x02",
    b'name = "x"\nq0 = [[0.0]]\n',
    b'name = "x"\nq0 = 1979-05-27T07:32:00Z\n',
    b"[[ik]]\nscheme = 'dls'\n",
    CASE_HEAD + b'dp = [1e999, 0, 0]\nduration = 1.0\nblend = 0.1\n[ik]\nscheme = "dls"\n',
    CASE_HEAD + b'dp = [0, 0, 0]\nduration = 9223372036854775807\nblend = 0.1\n[ik]\nscheme = "dls"\n',
    CASE_HEAD + b'dp = [0, 0, 0]\nduration = 1.0\nblend = 5e-324\n[ik]\nscheme = "dls"\n',
    CASE_HEAD + b'dp = [0, 0, 0]\nduration = 1.0\nblend = 0.1\n[ik]\nscheme = "dls"\nepsilon = 1e308\n',
    b"a = {" * 50,
]


def test_malformed_case_files_exit_2_with_one_line_and_write_nothing(tmp_path, capsys):
    for i, content in enumerate(MALFORMED):
        path = tmp_path / f"bad{i}.toml"
        path.write_bytes(content)
        out = tmp_path / f"out{i}"
        assert main(["run", str(path), "--out", str(out)]) == 2, content
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("error: "), (content, err)
        assert not out.exists()
