"""A search of the reconstructed parameters, jointly with the servo, against every reported quantity.

The parameters the scan lost (``docs/method.md``, section 1) that take
continuous values are searched on the grid :data:`CANDIDATES`: the upper-arm
length a2, the elbow offset a3, the speed limit of joints 1 to 3, and the
servo (:data:`SERVO_CANDIDATES`).  The signs of alpha and the theta offsets
are discrete, and not searched.  The singularity conditions the paper states
do not pin them (both are unchanged by the base heading, the direction of q4
and the sign of q5); the trajectories do: :func:`sign_variants` runs
Trajectories 1 and 2 in each of the eight variants those three choices make.

Each candidate runs the reproduction's cases on the batch engine and gets
the report's verdicts.  The loss (:data:`VERDICT_LOSS`) adds 0 for a row
that agrees, 1 for the same magnitude and 3 for one that differs; on a tie
today's table comes first, then the grid's order.  A candidate is adopted
only if it agrees on more rows than today's table and no row matches the paper
less well than today (:func:`adoptable`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

import numpy as np

from irb_drake.io.cases import Case
from irb_drake.io.servo_spec import IDEAL_SERVO, ServoSpec
from irb_drake.model.kinematics import ClosedFormKinematics
from irb_drake.model.robot import IRB2000, RobotTable
from irb_drake.studies.paper_report import build_report
from irb_drake.studies.reproduce import desired_path_sigma6_of
from irb_drake.studies.results_page import table_cell
from irb_drake.studies.servo_study import run_with_servo
from irb_drake.studies.verdicts import VERDICTS, Report

#: The grid: a2 and a3 [m] within about 10% and 0.06 m of the reconstruction, the joint 1-3 speed limit [rad/s]
#: at 90, 115 and 150 deg/s.
CANDIDATES = {
    "a2_m": (0.64, 0.675, 0.71, 0.745, 0.78),
    "a3_m": (0.065, 0.095, 0.125, 0.155, 0.185),
    "qdot_max_1_3_rad_s": (1.571, 2.01, 2.618),
}
SERVO_CANDIDATES = (IDEAL_SERVO, ServoSpec("delay", delay_periods=1), ServoSpec("first_order", time_constant_s=0.024))
VERDICT_LOSS = {"agrees": 0.0, "same magnitude": 1.0, "differs": 3.0}


@dataclass(frozen=True)
class Candidate:
    a2_m: float
    a3_m: float
    qdot_max_1_3_rad_s: float
    servo: ServoSpec

    def robot(self) -> RobotTable:
        dh = list(IRB2000.dh)
        dh[2] = replace(dh[2], a_m=self.a2_m)
        dh[3] = replace(dh[3], a_m=self.a3_m)
        speeds = (self.qdot_max_1_3_rad_s,) * 3 + IRB2000.qdot_max_rad_s[3:]
        return replace(IRB2000, name="irb2000-candidate", dh=tuple(dh), qdot_max_rad_s=speeds)

    def label(self) -> str:
        return (
            f"a2 {self.a2_m:g} m, a3 {self.a3_m:g} m, joints 1-3 {self.qdot_max_1_3_rad_s:g} rad/s, "
            f"{self.servo.label} servo"
        )


TODAY = Candidate(IRB2000.a2_m, IRB2000.a3_m, IRB2000.qdot_max_rad_s[0], IDEAL_SERVO)


@dataclass
class Evaluation:
    candidate: Candidate
    report: Report

    @property
    def verdicts(self) -> list[str]:
        return [r.verdict for r in self.report.rows]

    @property
    def loss(self) -> float:
        return sum(VERDICT_LOSS[v] for v in self.verdicts)

    def tally(self) -> dict[str, int]:
        return self.report.tally()


def evaluate(candidate: Candidate, cases: list[Case]) -> Evaluation:
    """The reproduction's cases with the candidate's table and servo, and their report."""
    robot = candidate.robot()
    results = run_with_servo(cases, candidate.servo, model=ClosedFormKinematics(robot))
    return Evaluation(candidate, build_report(results, desired_path_sigma6_of(results, robot), robot))


def worse_rows(candidate: Evaluation, today: Evaluation) -> list[int]:
    """The rows whose verdict is worse than today's (agrees > same magnitude > differs)."""
    pairs = zip(candidate.verdicts, today.verdicts, strict=True)
    return [i for i, (c, t) in enumerate(pairs) if VERDICTS.index(c) > VERDICTS.index(t)]


def adoptable(candidate: Evaluation, today: Evaluation) -> bool:
    """More rows agree, and no row loses the match it has today: none agrees less well than it does now."""
    return not worse_rows(candidate, today) and candidate.tally()["agrees"] > today.tally()["agrees"]


def search(cases: list[Case]) -> list[Evaluation]:
    """Every candidate of the grid, best first (by loss; today's table first among equals)."""
    grid = itertools.product(*CANDIDATES.values(), SERVO_CANDIDATES)
    evaluations = [evaluate(Candidate(*values), cases) for values in grid]
    return sorted(evaluations, key=lambda e: (e.loss, e.candidate != TODAY))


def today_of(evaluations: list[Evaluation]) -> Evaluation:
    """The evaluation of today's table and servo."""
    return next(e for e in evaluations if e.candidate == TODAY)


def sensitivity(evaluations: list[Evaluation]) -> dict[str, dict[int, int]]:
    """For each parameter, per row: how many of its values change the row's verdict from today's, the others
    held at today's values."""
    today = today_of(evaluations)
    out: dict[str, dict[int, int]] = {}
    for name in (*CANDIDATES, "servo"):
        others = {k: getattr(TODAY, k) for k in (*CANDIDATES, "servo") if k != name}
        line = [e for e in evaluations if all(getattr(e.candidate, k) == v for k, v in others.items())]
        out[name] = {i: sum(e.verdicts[i] != today.verdicts[i] for e in line) for i in range(len(today.verdicts))}
    return out


def most_agreeing_line(evaluations: list[Evaluation], today: Evaluation) -> str:
    """The candidate with the most agreements (least loss among them), and what it loses of today's."""
    most = min(evaluations, key=lambda e: (-e.tally()["agrees"], e.loss))
    lost = [
        f"{today.report.rows[i].case}: {today.report.rows[i].quantity} ({today.verdicts[i]} today, "
        f"{most.verdicts[i]} there)"
        for i in worse_rows(most, today)
    ]
    t = most.tally()
    return (
        f"* Most agreements ({most.candidate.label()}): loss {most.loss:g}, {t['agrees']} / {t['same magnitude']} / "
        f"{t['differs']}; "
        + ("adoptable." if adoptable(most, today) else f"not adoptable: it matches worse on {'; '.join(lost)}.")
    )


def fit_lines(evaluations: list[Evaluation]) -> list[str]:
    """The subsection "The reconstruction" of "What the model leaves open"."""
    today = today_of(evaluations)
    best = evaluations[0]
    rows = today.report.rows
    grid = "; ".join(f"{name} {', '.join(f'{v:g}' for v in values)}" for name, values in CANDIDATES.items())
    servos = ", ".join(s.label for s in SERVO_CANDIDATES)
    lines = [
        "# The reconstruction, fitted to the paper",
        "",
        f"{len(evaluations)} candidates: {grid}; servo {servos}. Loss: "
        + ", ".join(f"{v} {w:g}" for v, w in VERDICT_LOSS.items())
        + " per row; today's table first among equals. Generated by `irb-drake fit --docs docs`, with the "
        "figure below.",
        "",
        f"* Today's table ({TODAY.label()}): loss {today.loss:g}, {today.report.tally_text()}.",
        f"* Best candidate ({best.candidate.label()}): loss {best.loss:g}, {best.report.tally_text()}; "
        + (
            "adopted."
            if adoptable(best, today)
            else "not adopted: "
            + (
                "a row matches worse than today."
                if best.tally()["agrees"] > today.tally()["agrees"]
                else "it agrees on no more rows than today's table."
            )
        ),
        most_agreeing_line(evaluations, today),
        f"* Candidates that could be adopted: {sum(adoptable(e, today) for e in evaluations)} of {len(evaluations)}.",
        "",
        "| case | quantity | today | best candidate "
        "| values that change the verdict: a2, a3, joints 1-3 speed, servo |",
        "|---|---|---|---|---|",
    ]
    sens = sensitivity(evaluations)
    for i, row in enumerate(rows):
        counts = ", ".join(
            f"{sens[name][i]}/{len(values)}" for name, values in (*CANDIDATES.items(), ("servo", SERVO_CANDIDATES))
        )
        lines.append(
            f"| {row.case} | {row.quantity} | {row.verdict} | {best.report.rows[i].verdict} "
            f"({table_cell(best.report.rows[i].ours)}) | {counts} |"
        )
    return lines


@dataclass(frozen=True)
class SignVariant:
    """One of the tables the singularity conditions allow: the base turned by ``heading_rad`` about z (an
    offset of joint 1 of pi/2 + heading), and the directions of joints 4 and 5 (+1 as in the table, -1 reversed).
    """

    heading_rad: float
    joint4: int
    joint5: int

    def label(self) -> str:
        heading = "pi/2" if self.heading_rad == 0.0 else "-pi/2"
        return f"offset 1 {heading}, q4 {'+-'[self.joint4 < 0]}, q5 {'+-'[self.joint5 < 0]}"

    def case(self, case: Case) -> Case:
        """``case`` in this variant, written in the table's own coordinates: a variant's joint angles q are the
        table's (joint 4 and 5 flipped where reversed), and its base frame is the table's turned by the heading,
        so the move ``dp`` given in it is ``Rz(-heading) dp`` in the table's (the law is invariant under both)."""
        c, s = np.cos(self.heading_rad), np.sin(self.heading_rad)
        dp = np.array(case.dp)
        q0 = np.array(case.q0) * np.array([1, 1, 1, self.joint4, self.joint5, 1])
        return case.replace(q0=tuple(q0), dp=(c * dp[0] + s * dp[1], -s * dp[0] + c * dp[1], dp[2]))


SIGN_VARIANTS = tuple(SignVariant(h, j4, j5) for h in (0.0, np.pi) for j4 in (1, -1) for j5 in (1, -1))
TODAY_SIGNS = SIGN_VARIANTS[0]


@dataclass(frozen=True)
class VariantRun:
    variant: SignVariant
    min_sigma6_t1: float
    """Trajectory 1 (DLS): the smallest singular value of J over the run."""
    crossings_t2: int
    """Trajectory 2 a (two estimates): the crossings detected."""


def sign_variants(trajectory1: Case, trajectory2: Case) -> list[VariantRun]:
    """Trajectories 1 and 2 in each of :data:`SIGN_VARIANTS`, on the batch engine."""
    from irb_drake.loop.batch import simulate_batch

    t1 = simulate_batch([v.case(trajectory1) for v in SIGN_VARIANTS])
    t2 = simulate_batch([v.case(trajectory2) for v in SIGN_VARIANTS])
    smallest = t1.logs["jacobian_singular_values"][:, :, 5].min(axis=1)
    crossings = t2.logs["estimate_crossing"].sum(axis=1)
    return [VariantRun(v, float(smallest[i]), int(crossings[i])) for i, v in enumerate(SIGN_VARIANTS)]


def sign_variant_lines(runs: list[VariantRun], epsilon: float) -> list[str]:
    """The section on what pins the signs and offsets: a row per variant."""
    near = [r for r in runs if r.min_sigma6_t1 < 0.1 * epsilon]
    two = [r for r in runs if r.crossings_t2 == 2]
    both = [r.variant.label() for r in near if r in two]
    lines = [
        "## What pins the signs and offsets: the trajectories",
        "",
        "The singularity conditions of `docs/method.md` (section 1) hold in every variant below: they do not "
        "involve the base heading, and q5 = 0 does not depend on the directions of joints 4 and 5. The paper's "
        f"trajectories tell the variants apart. Trajectory 1 passes near the wrist singularity (smallest sigma6 "
        f"below {0.1 * epsilon:g}, a tenth of epsilon) in {len(near)} of {len(runs)}; Trajectory 2 gives the "
        f"paper's two crossings in {len(two)} of {len(runs)}; both hold in {len(both)} "
        f"({'; '.join(both) or 'none'}). Variants that differ only in the direction of joint 4 start Trajectory 1 "
        "at the same pose (q4 = 0 there) and so run it alike.",
        "",
        "| variant | T1 DLS: smallest sigma6 | T2 a: crossings detected |",
        "|---|---|---|",
    ]
    for r in runs:
        mark = " (this table)" if r.variant == TODAY_SIGNS else ""
        lines.append(f"| {r.variant.label()}{mark} | {r.min_sigma6_t1:.4f} | {r.crossings_t2} |")
    return lines


FIGURE = "figures/reconstruction_fit_loss.png"


def fit_markdown(evaluations: list[Evaluation], variants: list[VariantRun], epsilon: float) -> str:
    return "\n".join(
        [
            *fit_lines(evaluations),
            "",
            f"![loss over a2 and a3]({FIGURE})",
            "",
            *sign_variant_lines(variants, epsilon),
            "",
        ]
    )


def plot_loss(evaluations: list[Evaluation], path) -> None:
    """The smallest loss over the other parameters at each (a2, a3) of the grid."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a2, a3 = CANDIDATES["a2_m"], CANDIDATES["a3_m"]
    loss = np.full((len(a3), len(a2)), np.inf)
    for e in evaluations:
        i, j = a3.index(e.candidate.a3_m), a2.index(e.candidate.a2_m)
        loss[i, j] = min(loss[i, j], e.loss)
    fig, ax = plt.subplots(figsize=(6.5, 5))
    image = ax.imshow(loss, origin="lower", cmap="viridis_r")
    ax.set_xticks(range(len(a2)), [f"{x:g}" for x in a2])
    ax.set_yticks(range(len(a3)), [f"{x:g}" for x in a3])
    for i in range(len(a3)):
        for j in range(len(a2)):
            ax.text(j, i, f"{loss[i, j]:g}", ha="center", va="center", color="white", fontsize=9)
    ax.plot(a2.index(TODAY.a2_m), a3.index(TODAY.a3_m), "r+", ms=18, mew=2)
    ax.set_xlabel("a2 [m]")
    ax.set_ylabel("a3 [m]")
    fig.colorbar(image, label="smallest loss over speed limits and servos")
    ax.set_title("Loss of the reconstruction (+: today's table)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
