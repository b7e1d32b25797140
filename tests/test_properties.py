"""Property tests of the DLS solution, and fuzzing of the case loader and the command line."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from irb_drake.cli import main
from irb_drake.errors import InputError
from irb_drake.io.cases import case_from_dict, load_case_file
from irb_drake.model.kinematics import kinematics
from irb_drake.model.robot import IRB2000

from .law import dls_solve
from .test_cases import GOOD
from .test_weighting_feedback import weight_rows, weighting_matrix, wrist_normal

configurations = st.lists(st.floats(0.0, 1.0), min_size=6, max_size=6).map(
    lambda u: IRB2000.lower_limits + np.array(u) * (IRB2000.upper_limits - IRB2000.lower_limits)
)
velocities = st.lists(st.floats(-2.0, 2.0), min_size=6, max_size=6).map(np.array)


@settings(max_examples=400)
@given(q=configurations, v=velocities, lam=st.one_of(st.just(0.0), st.floats(1e-4, 0.2)))
def test_dls_solution_satisfies_the_normal_equations_and_the_dls_bound(q, v, lam):
    J = kinematics(q).J
    qdot, _, ok = dls_solve(J, v, lam**2)
    sigma = np.linalg.svd(J, compute_uv=False)
    if lam == 0.0 and sigma[-1] < 1e-6:
        return  # the plain inverse is undefined at a singularity (the cycle's fallback handles it)
    assert ok
    residual = (J.T @ J + lam**2 * np.eye(6)) @ qdot - J.T @ v
    scale = np.linalg.norm(J.T @ v) + (sigma[0] ** 2 + lam**2) * np.linalg.norm(qdot)
    assert np.linalg.norm(residual) <= 1e-9 * max(scale, 1e-12)
    if lam > 0:
        assert np.linalg.norm(qdot) <= np.linalg.norm(v) / (2 * lam) * (1 + 1e-9)


@settings(max_examples=300)
@given(q=configurations, v=velocities)
def test_undamped_dls_is_the_inverse_when_well_conditioned(q, v):
    J = kinematics(q).J
    if np.linalg.svd(J, compute_uv=False)[-1] < 0.05:
        return
    qdot, _, _ = dls_solve(J, v, 0.0)
    np.testing.assert_allclose(qdot, np.linalg.solve(J, v), rtol=1e-9, atol=1e-9)


@settings(max_examples=300)
@given(q=configurations, v=velocities, lam=st.one_of(st.just(0.0), st.floats(1e-4, 0.2)))
def test_weighted_solution_with_unit_weight_is_the_unweighted_one(q, v, lam):
    k = kinematics(q)
    n = wrist_normal(k.J)
    np.testing.assert_array_equal(weighting_matrix(n, 1.0), np.eye(6))
    Jt, vt = np.ascontiguousarray(k.J.copy()), np.array(v, dtype=float)
    weight_rows(n, 1.0, Jt)
    weight_rows(n, 1.0, vt)
    if lam == 0.0 and np.linalg.svd(k.J, compute_uv=False)[-1] < 1e-6:
        return
    np.testing.assert_allclose(dls_solve(Jt, vt, lam**2)[0], dls_solve(k.J, v, lam**2)[0], rtol=1e-12, atol=1e-12)


# --- fuzzing the case files ----------------------------------------------------------------------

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
