"""The command-line options that define a study (its :class:`.study_spec.StudySpec`), checked in one place."""

from __future__ import annotations

from typing import TYPE_CHECKING

from irb_drake.errors import InputError, first_line
from irb_drake.io.parameters import IKParameters
from irb_drake.io.validation import check_integer

if TYPE_CHECKING:
    from irb_drake.montecarlo.study_spec import StudySpec

#: The study's controller parameters unless given: the paper's Trajectory 1 values, with its feedback gain.
DEFAULT_PARAMETERS = IKParameters(epsilon=0.04, lambda_max=0.04, w_min=0.1, feedback_gain=12.0)
#: The schemes that cannot be batched, run through the Diagram on the subsample (those whose library is here).
DIAGRAM_SCHEMES = ("drake-diffik", "kdl-wdls", "sdls")
DEFAULT_RUNS = 1000
DEFAULT_CHUNK_SIZE = 250
DEFAULT_DIAGRAM_EVERY = 500
MAX_RUNS = 10**10
#: Machines like this one in the projected cluster of ``study-scale``.
DEFAULT_CLUSTER_NODES = 50


def add_study_spec_options(parser) -> None:
    d = DEFAULT_PARAMETERS
    parser.add_argument("--runs", type=int, default=DEFAULT_RUNS, help="trajectories to draw (default: %(default)s)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the draws, >= 0 (default: %(default)s)")
    parser.add_argument(
        "--chunk-size", type=int, default=DEFAULT_CHUNK_SIZE, help="runs per chunk (default: %(default)s)"
    )
    parser.add_argument(
        "--diagram-every",
        type=int,
        default=DEFAULT_DIAGRAM_EVERY,
        help="also run one run in N (every Nth block of one run per kind) through the Diagram with Drake's QP, "
        "KDL and SDLS; 0: never (default: %(default)s)",
    )
    parser.add_argument("--epsilon", type=float, default=d.epsilon, help="singular region size (default: %(default)s)")
    parser.add_argument("--lambda-max", type=float, default=d.lambda_max, help="largest damping (default: %(default)s)")
    parser.add_argument("--w-min", type=float, default=d.w_min, help="smallest wrist weight (default: %(default)s)")
    parser.add_argument(
        "--feedback-gain", type=float, default=d.feedback_gain, help="feedback gain K [1/s] (default: %(default)s)"
    )
    parser.add_argument(
        "--robot",
        metavar="FILE",
        help="another arm than the IRb 2000: a TOML file with a [robot] table, as in case files (its singular "
        "configurations are found numerically; the Diagram schemes are IRb-only and do not run)",
    )


def unavailable_diagram_schemes() -> dict[str, str]:
    """:data:`DIAGRAM_SCHEMES` whose libraries cannot be loaded here, each with why (its ImportError)."""
    from irb_drake.schemes.catalog import SCHEMES  # the command line's help needs none of it

    missing = {}
    for name in DIAGRAM_SCHEMES:
        try:
            SCHEMES[name].make(DEFAULT_PARAMETERS)
        except ImportError as err:
            missing[name] = first_line(err)
    return missing


def available_diagram_schemes() -> tuple[str, ...]:
    """:data:`DIAGRAM_SCHEMES` whose libraries can be loaded here."""
    missing = unavailable_diagram_schemes()
    return tuple(name for name in DIAGRAM_SCHEMES if name not in missing)


def study_spec(args) -> StudySpec:
    """The study the options describe; errors name the option."""
    try:
        params = IKParameters(
            epsilon=args.epsilon, lambda_max=args.lambda_max, w_min=args.w_min, feedback_gain=args.feedback_gain
        )
    except InputError as err:
        raise InputError("--" + err.field.removeprefix("ik.").replace("_", "-"), err.message) from None
    return make_study_spec(
        runs=args.runs,
        seed=args.seed,
        chunk_size=args.chunk_size,
        parameters=params,
        diagram_every=args.diagram_every,
        robot=getattr(args, "robot", None),
    )


def make_study_spec(
    *,
    runs: int = DEFAULT_RUNS,
    seed: int = 0,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    parameters: IKParameters = DEFAULT_PARAMETERS,
    diagram_every: int = DEFAULT_DIAGRAM_EVERY,
    robot: str | None = None,
) -> StudySpec:
    """A study of every batch scheme (and, on the IRb 2000, the Diagram schemes whose libraries load here on the
    subsample), checked as the command line checks its options (``robot``: a TOML file with a ``[robot]``
    table)."""
    from irb_drake.montecarlo.study_spec import StudySpec
    from irb_drake.schemes.catalog import SCHEMES

    every = check_integer("--diagram-every", diagram_every, minimum=0, maximum=MAX_RUNS)
    table, kinds = study_robot(robot) if robot else (None, ())
    return StudySpec(
        seed=check_integer("--seed", seed, minimum=0, maximum=2**63 - 1),
        runs=check_integer("--runs", runs, minimum=1, maximum=MAX_RUNS),
        chunk_size=check_integer("--chunk-size", chunk_size, minimum=1, maximum=100_000),
        parameters=parameters,
        batch_schemes=tuple(name for name, s in SCHEMES.items() if s.batchable),
        diagram_schemes=available_diagram_schemes() if every and table is None else (),
        diagram_every=every,
        robot=table,
        arm_kinds=kinds,
    )


def study_robot(path: str) -> tuple[dict, tuple[str, ...]]:
    """The ``[robot]`` table of ``--robot FILE``, its paths made absolute, checked by loading the arm (one line
    naming ``--robot`` for anything wrong), and the kinds its runs take
    (:func:`~irb_drake.montecarlo.arm_trajectories.arm_kinds`)."""
    from pathlib import Path

    from irb_drake.io.robot_spec import RobotSpec
    from irb_drake.io.toml_file import read_toml_file
    from irb_drake.model.arm import compiled_arm
    from irb_drake.model.plant_kinematics import robot_model
    from irb_drake.montecarlo.arm_trajectories import arm_kinds

    data = read_toml_file("--robot", Path(path))
    try:
        if "robot" not in data:
            raise InputError("robot", "missing: the file must hold a [robot] table")
        robot = RobotSpec.from_table(data["robot"], Path(path).resolve().parent)
        model = robot_model(robot)
    except InputError as err:
        raise InputError(f"--robot: {err.field}", err.message) from None
    if model.num_joints < 6:
        raise InputError("--robot", f"the arm has {model.num_joints} joints; the study needs at least 6")
    if compiled_arm(model) is None:  # the batch engine, the measures and the drawing run compiled arms only
        reason = getattr(model, "kinematics_source", "it is neither the closed form nor a serial chain")
        raise InputError("--robot", f"the study runs serial chains only: {reason}")
    kinds = arm_kinds(model, robot)  # an arm whose runs of a kind cannot be drawn is refused now, not mid-study
    table = robot.to_table()
    table["model"] = str(Path(table["model"]).resolve())
    return table, kinds
