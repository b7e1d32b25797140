"""The rules of every verdict of the results page: a row of the paper's number beside ours, and the one table of
stated rules (:data:`CRITERIA`) that judges it."""

from __future__ import annotations

from dataclasses import dataclass, field

from irb_drake.analysis.summary import REACHED_TOLERANCE_M, REACHED_TOLERANCE_RAD


@dataclass
class Row:
    case: str
    quantity: str
    paper: str
    ours: str
    verdict: str  # "agrees", "same magnitude", "differs": the worst of ``parts``
    note: str
    parts: tuple[tuple[str, str], ...] = ()
    """Each rule of :data:`CRITERIA` the row was judged by, with the verdict it gave."""

    @property
    def criteria(self) -> str:
        return ", ".join(name for name, _ in self.parts)


@dataclass
class Report:
    rows: list[Row] = field(default_factory=list)
    """The reported quantities, the feedback cases read as the text has them (K = 12 I by eqs. 25-26)."""
    derived: list[Row] = field(default_factory=list)
    shaped_rows: list[Row] = field(default_factory=list)
    """The feedback cases' rows under the other reading, the shaped gain of eq. 27."""

    def shaped_reading(self) -> list[Row]:
        """:attr:`rows` with the feedback cases' rows of the shaped reading in place of the text's."""
        shaped = {(r.case, r.quantity): r for r in self.shaped_rows}
        return [shaped.get((r.case, r.quantity), r) for r in self.rows]

    def tally(self, rows: list[Row] | None = None) -> dict[str, int]:
        """How many reported quantities get each verdict (of :attr:`rows`, or of ``rows``)."""
        rows = self.rows if rows is None else rows
        return {v: sum(r.verdict == v for r in rows) for v in VERDICTS}

    def tally_text(self, rows: list[Row] | None = None) -> str:
        """The tally as "agree / same magnitude / differ"."""
        return " / ".join(str(count) for count in self.tally(rows).values())


#: The verdict bands.  A simulated value "agrees" with the paper's within this factor (20%), and has the
#: "same magnitude" within the second; beyond, it "differs".
AGREE_FACTOR = 1.2


SAME_MAGNITUDE_FACTOR = 2.0


#: A time (a singularity, a crossing, the end of an interval) "agrees" within the first of these of the paper's,
#: about four control periods, and has the "same magnitude" within the second [s].
AGREE_TIME_S = 0.05


SAME_MAGNITUDE_TIME_S = 0.15


#: An estimate "misses" a singularity where it stays above this many times the true sigma6 there.
MISSED_FACTOR = 2.0


VERDICTS = ("agrees", "same magnitude", "differs")


#: Every rule a verdict is rendered from, by name, as the page states it; each row names the rules it was judged
#: by, and the worst verdict of its parts is the row's.
CRITERIA = {
    "ratio": f"agrees within a factor {AGREE_FACTOR:g} of the paper's value, same magnitude within a factor "
    f"{SAME_MAGNITUDE_FACTOR:g}, else differs",
    "bound": f"a value the paper gives as a bound: agrees below it, same magnitude below {SAME_MAGNITUDE_FACTOR:g}x "
    "it, else differs",
    "time": f"a time: agrees within {AGREE_TIME_S:g} s of the paper's, same magnitude within "
    f"{SAME_MAGNITUDE_TIME_S:g} s, else differs",
    "interval": "an interval: each end by the time rule, the worse end decides",
    "present": "an event the paper reports (a saturation, a detected crossing): agrees where it happens in the run, "
    "else differs",
    "absent": "an event the paper reports absent (a feasible run, no saturation): agrees where it does not happen, "
    "else differs",
    "lower": f"a value the paper reports much lower than another: agrees at least {SAME_MAGNITUDE_FACTOR:g}x lower, "
    f"same magnitude at least {AGREE_FACTOR:g}x lower, else differs",
    "missed": f"a missed singularity: agrees where the estimate stays above {MISSED_FACTOR:g}x the true sigma6 there "
    "and detects no crossing, else differs",
    "converges": f"an error the paper reports converging to zero: agrees where the run ends within "
    f"{REACHED_TOLERANCE_M * 1e3:g} mm and {REACHED_TOLERANCE_RAD:g} rad of its target, else differs",
    "contrast": f"a contrast the paper draws between two runs: agrees where the two differ by at least "
    f"{SAME_MAGNITUDE_FACTOR:g}x the way the paper says, else differs",
    "smaller": "a value the paper reports smaller than another's: agrees where it is, else differs",
}


def judge_ratio(ours: float, paper: float) -> str:
    ratio = ours / paper
    if 1.0 / AGREE_FACTOR <= ratio <= AGREE_FACTOR:
        return "agrees"
    return "same magnitude" if 1.0 / SAME_MAGNITUDE_FACTOR <= ratio <= SAME_MAGNITUDE_FACTOR else "differs"


def ratio_verdict(ours: float, paper: float) -> tuple[str, str]:
    return judge_ratio(ours, paper), f"{ours / paper:.2f}x the paper's value"


def _bound_verdict(ours: float, bound: float) -> str:
    """A value the paper reports only as "below ``bound``"."""
    return "agrees" if ours < bound else "same magnitude" if ours < SAME_MAGNITUDE_FACTOR * bound else "differs"


def time_verdict(ours_s: float, paper_s: float) -> str:
    gap = abs(ours_s - paper_s)
    return "agrees" if gap <= AGREE_TIME_S else "same magnitude" if gap <= SAME_MAGNITUDE_TIME_S else "differs"


def _lower_verdict(times_lower: float) -> str:
    return (
        "agrees"
        if times_lower >= SAME_MAGNITUDE_FACTOR
        else "same magnitude"
        if times_lower >= AGREE_FACTOR
        else ("differs")
    )


def _event(happens: bool) -> str:
    return "agrees" if happens else "differs"


#: The rules of :data:`CRITERIA` as functions of the measured (and reported) values.
JUDGE = {
    "ratio": judge_ratio,
    "bound": _bound_verdict,
    "time": time_verdict,
    "interval": lambda ours, paper: _worst(time_verdict(ours[0], paper[0]), time_verdict(ours[1], paper[1])),
    "present": _event,
    "absent": lambda happens: _event(not happens),
    "lower": _lower_verdict,
    "missed": lambda ratio, crossings: _event(ratio > MISSED_FACTOR and not crossings),
    "converges": _event,
    "contrast": lambda times: _event(times >= SAME_MAGNITUDE_FACTOR),
    "smaller": _event,
}


def row(case: str, quantity: str, paper: str, ours: str, note: str, *parts: tuple) -> Row:
    """A row whose verdict is rendered from ``parts``, each ``(criterion, *the values it is applied to)`` of
    :data:`CRITERIA`: the worst of their verdicts."""
    verdicts = tuple((name, JUDGE[name](*values)) for name, *values in parts)
    return Row(case, quantity, paper, ours, _worst(*(v for _, v in verdicts)), note, verdicts)


def _worst(*verdicts: str) -> str:
    return max(verdicts, key=VERDICTS.index)
