"""What the paper reports of its Section V: its numbers (:data:`PAPER`, ``docs/method.md`` table "Reported
results"), the outcome it gives each case, and the two readings of its feedback gain."""

from __future__ import annotations

import numpy as np

from irb_drake.io.cases import Case

#: The paper's reported values (real robot), quoted from the paper.
PAPER = {
    "traj1-dls": {"peak_speed": 2.0, "e_t": 0.055, "e_o": 0.06, "t_singularity": 0.6},
    "traj1-wdls": {"e_t": 0.0025, "e_o": 0.12},
    "traj1-dls-fb": {
        "saturation": "joints 4 and 6 at +5 and -5 rad/s, 0.6-0.8 s",
        "saturation_s": (0.6, 0.8),
        "reorientation": np.pi,
    },
    "traj1-wdls-fb": {"peak_below": 5.0},
    "traj2-a": {"crossings": (0.15, 0.37), "t_wrist": 0.22, "peak_below": 1.2, "e_t": 0.03, "e_o": 0.015},
    "cruise_m_s": {"traj1-dls": 0.5, "traj2-a": 0.166},
    # Section IV's flop counts of one cycle: kinematics and Jacobian, the solve of eq. 4, the sigma6 and sigma5
    # estimates; Section V: run on a 25 MHz Motorola 68040 every 12 ms
    "flops": {"kinematics": 127, "solve": 466, "sigma6": 92, "sigma5": 115},
    "traj2-b": {"joint1_saturation": -2.0},
}


def expected_outcome(case: Case, final_errors: tuple[float, float] | None = None) -> str | None:
    """What the paper reports for a built-in case left short of its final pose, in words, and where the run's
    ``final_errors`` (translation [m], orientation [rad]) stand against it; None for other cases."""
    from irb_drake.io.cases import BUILTIN_CASES

    if BUILTIN_CASES.get(case.name) != case:
        return None
    reported = PAPER.get(case.name, {})
    if case.name == "traj2-b":  # the paper gives its errors against case a)'s
        reference, words = PAPER["traj2-a"], "errors a little smaller than case a)'s"
    elif "e_t" in reported:
        reference, words = reported, "for this case"
    else:
        return None
    said = f"{reference['e_t']:g} m and {reference['e_o']:g} rad"
    text = (
        f"expected: the paper reports {said} for this case"
        if reference is reported
        else (f"expected: the paper reports {words} ({said})")
    )
    if final_errors is not None:
        translation, orientation = final_errors
        text += (
            f"; this run's are {translation / reference['e_t']:.2g} and {orientation / reference['e_o']:.2g} times "
            "those"
        )
    return text + "; without feedback, what the damping gives up in the singular region is not recovered"


#: The report's extra runs: the paper's remedy of eq. 27, the shaped feedback gain, on the two feedback cases,
#: which follow the text of Section V (K = 12 I by eqs. 25-26).
SHAPED = {"traj1-dls-fb": "traj1-dls-fb-shaped", "traj1-wdls-fb": "traj1-wdls-fb-shaped"}


#: The sentences of the paper the feedback cases follow (``docs/method.md``, section 6).
FEEDBACK_READING = (
    'Section V: "The same experiments were repeated with a feedback correction term according to (25) and (26) '
    'with K = diag(12...12)". It names K, not K0, and cites (25) and (26), not the shaping of (27); and '
    'Section III-D motivates rho = 0 inside the singular region by what this case shows: "if a velocity is '
    "assigned along a near-degenerate direction and a nonzero gain is used for the feedback correction term, "
    "the error e will eventually approach zero; however, the resulting joint velocities may cause the "
    'manipulator to reach the joint limits".'
)


#: What speaks for the other reading, the shaped gain of eq. 27, in the paper's words.
SHAPED_READING = (
    'Section III-D says "it is important to have rho = 0 inside the singular region" and that "interpolation had '
    'to be performed when epsilon < sigma6 < 4 epsilon", and Section V says the error "converged to zero after '
    'leaving the singular region", which a gain that is zero inside it gives.'
)


def shaped_case(base: Case) -> Case:
    """``base``, a feedback case of the paper, with the gain shaping rho of eq. 27 (the paper's remedy)."""
    from dataclasses import replace

    return base.replace(name=SHAPED[base.name], ik=replace(base.ik, gain_shaping=True))
