"""What the command line prints: a run's summary, the files written, a progress line on a terminal."""

from __future__ import annotations

import sys
import time


def _format_joint_values(values, names, fmt: str = "{:.2f}") -> str:
    return "  ".join(f"{name}: {fmt.format(v)}" for name, v in zip(names, values, strict=True))


def _format_intervals(intervals, names) -> str:
    """``(joint, start, end)`` intervals, the joints 1..n, by the model's joint names."""
    if not intervals:
        return "none"
    return ", ".join(f"{names[j - 1]} {a:.3f}-{b:.3f} s" for j, a, b in intervals)


def print_summary(summary, wall_time_s: float, expected: str | None = None) -> None:
    """A short human summary of one run; ``expected`` says why a built-in case ends short of its target."""
    s = summary
    print(
        f"{s.case}: {s.steps} steps of {s.period_s * 1e3:g} ms "
        f"({s.final_time_s:g} s simulated in {wall_time_s:.2f} s wall time)"
    )
    print(
        f"  final error: translation {s.final_translation_error_m:.3g} m, "
        f"orientation {s.final_orientation_error_rad:.3g} rad"
    )
    print(f"  peak joint speed [rad/s]: {_format_joint_values(s.peak_joint_speed_rad_s, s.joint_names)}")
    print(f"  speed saturation: {_format_intervals(s.saturation_intervals_s, s.joint_names)}")
    if s.range_limit_intervals_s:
        print(f"  joint range limits: {_format_intervals(s.range_limit_intervals_s, s.joint_names)}")
    if s.target_reached:
        print("  target: reached")
    else:
        if s.target_reachable is None:
            why = f" ({s.target_unreachable_reason})"
        else:
            why = "" if s.target_reachable else f" (out of reach: {s.target_unreachable_reason})"
        print(
            f"  target not reached: {s.final_translation_error_m:.3g} m and "
            f"{s.final_orientation_error_rad:.3g} rad from the final pose{why}"
        )
        if expected is not None:
            print(f"    {expected}")
    for a, b, names in s.fault_intervals_s:
        print(f"  FAULT {a:.3f}-{b:.3f} s: {', '.join(names)} (zero increments commanded)")
    crossings = ", ".join(f"{t:.3f} s" for t in s.sigma_crossings_s) or "none"
    print(
        f"  smallest sigma6 {s.min_sigma6:.3g} at {s.time_of_min_sigma6_s:.3f} s; "
        f"estimate crossings: {crossings}; largest sigma6 estimate error {s.max_sigma6_estimate_error:.2e}"
    )


#: A run shows its progress on a terminal once it has taken this long [s].
PROGRESS_AFTER_S = 2.0


class TerminalProgress:
    """A progress callback for :func:`irb_drake.sim.simulation.run_case` that keeps one line on standard error
    once the run has taken :data:`PROGRESS_AFTER_S`; :meth:`clear` removes it (at the end, or on an interrupt,
    so that an error line starts a line of its own)."""

    def __init__(self, name: str):
        self.name, self.start, self.width = name, time.monotonic(), 0

    def __call__(self, t_s: float, end_s: float) -> None:
        elapsed = time.monotonic() - self.start
        if elapsed < PROGRESS_AFTER_S:
            return
        line = f"{self.name}: {t_s:.2f} of {end_s:.2f} s simulated, {t_s / elapsed:.2f}x real time (Ctrl-C stops)"
        print("\r" + line.ljust(self.width), end="", file=sys.stderr, flush=True)
        self.width = max(self.width, len(line))

    def clear(self) -> None:
        if self.width:
            print("\r" + " " * self.width + "\r", end="", file=sys.stderr, flush=True)
            self.width = 0


def written(files) -> str:
    return "wrote " + ", ".join(str(f) for f in files)
