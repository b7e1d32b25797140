"""Other singularity-handling schemes, to compare the paper's against on the same diagram.

Each module holds one scheme (its velocity law ``qdot = law(q, v)``, or the paper's family) and its
``SCHEMES`` entries; :mod:`irb_drake.schemes.catalog` lists them all with
the controller system that runs each.
"""
