"""Other singularity-handling schemes, to compare the paper's against on the same diagram.

Each module holds one scheme's velocity law, a pure function
``qdot = law(q, v)``; :mod:`irb_drake.schemes.catalog` lists them all with
the controller system that runs each.
"""
