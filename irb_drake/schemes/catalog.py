"""The singularity-handling schemes compared by ``irb-drake compare``, each a controller system.

All run in the same Diagram (trajectory source, controller, servo) and see the case's epsilon and lambda_max
where they have such parameters.  Every module of :mod:`irb_drake.schemes` that defines ``SCHEMES`` (a tuple
of :class:`CatalogEntry`) and ``RANK`` (where its schemes come in the list) adds its schemes here: adding a scheme is
one new module.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable
from dataclasses import dataclass, replace

from pydrake.systems.framework import LeafSystem

from irb_drake.io.parameters import IKParameters
from irb_drake.loop.ik_step import Law, VelocityLaw
from irb_drake.model.kinematics import IRB2000_KINEMATICS
from irb_drake.systems.ik_controller import IKController


@dataclass(frozen=True)
class CatalogEntry:
    name: str
    label: str
    description: str
    make: Callable[[IKParameters], LeafSystem]
    changes: dict | None = None
    """For a scheme of our controller, the changes to the case's parameters that make it; None otherwise."""
    reads: tuple[str, ...] = ("feedback_gain",)
    """The case's parameters (``IKParameters`` fields) a baseline reads; for ours, :meth:`parameters_read`."""

    @property
    def batchable(self) -> bool:
        """True when the batch engine (:func:`irb_drake.loop.batch.simulate_batch`) can run it."""
        return self.changes is not None

    def parameters_read(self, params: IKParameters) -> tuple[str, ...]:
        """The fields of ``params`` this scheme's controller reads: a study stores the others as null."""
        if self.changes is None:
            return self.reads
        weighted = self.parameters(params).scheme == "wdls"
        return ("epsilon", "lambda_max", *(("w_min",) if weighted else ()), "feedback_gain")

    def parameters(self, params: IKParameters) -> IKParameters:
        """The case's parameters as this scheme of our controller runs them."""
        if self.changes is None:
            raise ValueError(f"{self.name} is not a scheme of our controller")
        return replace(params, **self.changes)


def velocity_law_controller(name: str, law: Law, params: IKParameters) -> LeafSystem:
    """The controller of a resolved-rate law on the IRb 2000 (:class:`~irb_drake.loop.ik_step.VelocityLaw`), with
    the case's feedback gain."""
    return IKController(VelocityLaw(name, law, IRB2000_KINEMATICS, feedback_gain=params.feedback_gain))


def _discover() -> dict[str, CatalogEntry]:
    import irb_drake.schemes as package

    modules = [importlib.import_module(f"{package.__name__}.{m.name}") for m in pkgutil.iter_modules(package.__path__)]
    ranked = sorted((module.RANK, module.__name__, module.SCHEMES) for module in modules if hasattr(module, "SCHEMES"))
    schemes: dict[str, CatalogEntry] = {}
    for _, module_name, entries in ranked:
        for scheme in entries:
            if scheme.name in schemes:
                raise ValueError(f"{module_name}: a second scheme named {scheme.name!r}")
            schemes[scheme.name] = scheme
    return schemes


SCHEMES: dict[str, CatalogEntry] = _discover()
