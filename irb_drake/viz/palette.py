"""The figures' colours and line styles: the Okabe-Ito colours, told apart with any colour vision, and, past
them, a dash pattern and a width of each line's own, so that where two lines lie on each other both show."""

from __future__ import annotations

#: Okabe and Ito's eight colours (black last).
COLOURS = ("#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#F0E442", "#000000")
#: Dash patterns (on, off, ...) in points, the first a solid line.
DASHES = ((None, None), (6, 2), (2, 2), (8, 2, 2, 2), (4, 4), (1, 1), (10, 3), (3, 1, 1, 1), (5, 1), (2, 4))


def line_style(i: int) -> dict:
    """Line ``i``'s colour, dash pattern and width (matplotlib keywords): no two alike up to 80 lines."""
    style: dict = {"color": COLOURS[i % len(COLOURS)], "lw": 2.4 - 0.15 * (i // len(COLOURS) % 8)}
    dashes = DASHES[(i // len(COLOURS) + i) % len(DASHES)]
    if dashes != (None, None):
        style["dashes"] = dashes
    return style
