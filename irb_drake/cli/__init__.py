"""The ``irb-drake`` command line (:func:`main`; the program is :func:`run`)."""

from irb_drake.cli.main import main, run

__all__ = ["main", "run"]
