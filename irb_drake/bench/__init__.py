"""Benchmarks against anchors measured in the same run (``irb-drake bench``) and the flop count of a cycle.

No run imports this package: it times and counts the rest.
"""
