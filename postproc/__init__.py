"""couette.postproc: analyses of grain trajectories in a 2D Couette cell.

Lengths in mean grain diameters d, times in seconds of the paper's clock,
r = R - R_i measured from the wheel surface outward, theta along the wheel's motion.
"""
