"""Seeing it: Meshcat (the robot, replays, live teleoperation), Graphviz drawings, the paper's figures."""
