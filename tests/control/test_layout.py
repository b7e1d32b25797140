"""The records' field codes written in ``layout.py`` are those of the rule it states: a fixed-size field's code is
its index in the vector, each lettered field's the fixed size plus its rank among them."""

from __future__ import annotations

from irb_drake.control import layout


def _rule(fields) -> dict[str, int]:
    codes, offset, lettered = {}, 0, 0
    fixed = sum(size for _, size, _, _ in fields if isinstance(size, int))
    for name, size, _, _ in fields:
        if isinstance(size, int):
            codes[name.upper()], offset = offset, offset + size
        else:
            codes[name.upper()], lettered = fixed + lettered, lettered + 1
    return codes


def test_every_field_has_its_code_written_as_the_rule_gives_it():
    for fields in (layout.ESTIMATE_FIELDS, layout.RESULT_FIELDS, layout.POSTURE_FIELDS):
        for name, code in _rule(fields).items():
            assert getattr(layout, name) == code, name


def test_a_field_starts_where_its_code_and_the_sizes_put_it():
    n = 7
    m = layout.solve_size(n)
    slices = layout.estimate_slices(n)
    for name, _, _, _ in layout.ESTIMATE_FIELDS:
        start = layout.field_start(getattr(layout, name.upper()), layout.ESTIMATE_FIXED_SIZE, m)
        assert start == slices[name].start, name
