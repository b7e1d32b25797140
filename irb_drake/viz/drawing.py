"""``irb-drake diagram``: the case-study Diagram drawn from Drake's own Graphviz description."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.io.outputs import Writer, text_writer
from irb_drake.sim.builders import build_case_diagram

#: The case drawn (every case has the same structure; this one uses every feature).
DRAWN_CASE = "traj1-wdls-fb"
#: File stem -> whether the loggers are drawn.
DIAGRAMS = {"irb2000_control_loop": False, "irb2000_case_study": True}
#: Where the committed drawings live in a source checkout.
DIAGRAMS_DIR = Path(__file__).resolve().parents[2] / "diagrams"


def graphviz_dot(with_loggers: bool) -> str:
    """Drake's ``GetGraphvizString`` of the case-study Diagram, with its system ids made stable.

    Drake names the graph, its clusters and its nodes (``s<id>``) after system
    ids, a process-wide counter; the graph's id becomes 0 and the nodes are
    numbered 1, 2, ... in order of appearance, so the text depends only on the
    diagram's structure; the edges are sorted.
    """
    built = build_case_diagram(BUILTIN_CASES[DRAWN_CASE], log=with_loggers)
    dot = _label_demultiplexers(built.diagram.GetGraphvizString(max_depth=1), built.diagram)
    system_id = re.match(r"digraph _(\d+) \{", dot).group(1)
    dot = re.sub(rf"\bdigraph _{system_id}\b", "digraph _0", dot)
    dot = re.sub(rf"\bcluster{system_id}(diagram|subsystems)\b", r"cluster0\1", dot)
    numbers: dict[str, str] = {}
    dot = re.sub(r"\bs(\d+)\b", lambda m: "s" + numbers.setdefault(m.group(1), str(len(numbers) + 1)), dot)
    # Drake lists the edges in an order that varies from run to run; sort them.
    lines = dot.split("\n")
    edge = re.compile(r"^s\d+:\w+:e -> s\d+:\w+:w$")
    edges = sorted((line for line in lines if edge.match(line)), key=lambda e: [int(n) for n in re.findall(r"\d+", e)])
    first = next(i for i, line in enumerate(lines) if edge.match(line))
    rest = [line for line in lines if not edge.match(line)]
    return "\n".join(rest[:first] + edges + rest[first:])


def diagram_writers() -> tuple[dict[str, Writer], str | None]:
    """The ``.dot`` files (and ``.svg`` files when Graphviz's ``dot`` is installed) of :data:`DIAGRAMS`.

    Returns the writers and, when ``dot`` is missing, a message saying how to get the SVGs.
    """
    texts = {f"{stem}.dot": graphviz_dot(loggers) for stem, loggers in DIAGRAMS.items()}
    dot_exe = shutil.which("dot")
    writers = {name: text_writer(text) for name, text in texts.items()}
    if not dot_exe:
        stem = next(iter(DIAGRAMS))
        return writers, (
            "Graphviz 'dot' not found: wrote .dot files only. Install it (Debian/Ubuntu: apt-get install graphviz) "
            f"and run, for each file: dot -Tsvg {stem}.dot -o {stem}.svg"
        )
    for name, text in texts.items():
        svg = subprocess.run([dot_exe, "-Tsvg"], input=text, capture_output=True, text=True, check=True).stdout
        writers[name.replace(".dot", ".svg")] = text_writer(svg)
    return writers, None


def _demultiplexer_outputs(diagram) -> dict[str, list[str]]:
    """What each output of the diagram's Demultiplexers carries, by the name of the system each cuts (a
    ``<system>_pieces`` cuts ``<system>``'s telemetry): the source's desired motion, the controller's pieces
    (:func:`~irb_drake.sim.builders.controller_cut`); a piece no port reads is "(not used)"."""
    from pydrake.systems.primitives import Demultiplexer

    from irb_drake.loop.telemetry import source_slices
    from irb_drake.sim.builders import controller_cut
    from irb_drake.systems import CartesianTrajectorySource

    systems = {system.get_name(): system for system in diagram.GetSystems()}
    labels = {}
    for name, system in systems.items():
        cut = systems.get(name.removesuffix("_pieces"))
        if not isinstance(system, Demultiplexer) or cut is None or not name.endswith("_pieces"):
            continue
        if isinstance(cut, CartesianTrajectorySource):
            labels[name] = list(source_slices())
        else:
            sizes, index = controller_cut(cut.GetInputPort("joint_positions").size())
            names = ["(not used)"] * len(sizes)
            for piece, i in index.items():
                names[i] = piece
            labels[name] = names
    return labels


def _label_demultiplexers(dot: str, diagram) -> str:
    """Drake's Graphviz text with each Demultiplexer output ``y<i>`` named by what it carries."""
    for name, outputs in _demultiplexer_outputs(diagram).items():
        start = dot.index(f"name={name}\n")
        end = dot.index("</TABLE>", start)
        node = dot[start:end]
        for i, label in enumerate(outputs):
            node = node.replace(f'<TD PORT="y{i}" BORDER="1" >y{i}</TD>', f'<TD PORT="y{i}" BORDER="1" >{label}</TD>')
        dot = dot[:start] + node + dot[end:]
    return dot
