"""A case's name is a plain name, all of it."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import assert_case_file_refused

_CASE = (Path(__file__).parent.parent / "fixtures" / "my_case.toml").read_text()


@pytest.mark.parametrize("name", ["abc\\n", "abc\\n\\n", "abc/def", "-abc"])
def test_a_name_that_is_not_plain_to_its_end_is_refused(tmp_path, capsys, name):
    text = _CASE.replace('name = "my-case"', f'name = "{name}"')
    assert_case_file_refused(tmp_path, capsys, text, "error: name: ")
    assert not (tmp_path / "runs").exists()
