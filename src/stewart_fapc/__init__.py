"""stewart-fapc: simulate, identify and control hydraulic 6-DOF Stewart platforms.

Implements and reproduces "Sliding Mode Control with Fuzzy Adaptive Perturbation
Compensator for 6-DOF Parallel Manipulator" on a Drake MultibodyPlant.
"""

__version__ = "0.1.0"
