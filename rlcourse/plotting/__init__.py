"""Plots for the course, one module per topic.

- ``rlcourse.plotting.training``: training curves and the live Episode-Manager-style plot.
- ``rlcourse.plotting.concepts``: the robot vacuum's path, CliffWalking paths.
- ``rlcourse.plotting.pendulum``: swing-up trajectories, filmstrips, animations.
- ``rlcourse.plotting.acc``: cruise-control signals like the MATLAB example's figures.
"""
