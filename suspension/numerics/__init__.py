"""Numerics that know no physics: the generic steppers, their status rows, solvers.

The fixed-step ROS2 (:mod:`.ros2`) and RK4 (:mod:`.rk4`) steppers, written once
as templates and compiled per model (:mod:`.kernel_template`), the kernels'
status rows (:mod:`.kernel_status`), the sparse LU of the step matrix
(:mod:`.sparse_lu`), scipy's stiff reference solver and Newton's method
(:mod:`.reference_solver`, :mod:`.newton`), labelled trajectories
(:mod:`.trajectory`), the choice of threaded or one-thread kernels
(:mod:`.thread_policy`) and the first-use note (:mod:`.first_use`). Imports
nothing of the packages above it.
"""
