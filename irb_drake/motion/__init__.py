"""Desired end-effector motion: the paper's blended line, and twist commands integrated into poses."""
