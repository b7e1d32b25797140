"""``python -m irb_drake.cli``: the ``irb-drake`` program."""

from irb_drake.cli.main import run

run()
