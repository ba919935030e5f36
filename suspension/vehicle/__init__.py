"""One corner of the car: strut, quarter car, the coupled valve plant, its kernel functions.

The hydro-pneumatic strut (:mod:`.strut`) and quarter car (:mod:`.quarter_car`),
the coupled valve + strut + car and the physics every plant variant shares
(:mod:`.plant`: the car's equations, the tyre, the strut force and pressure),
its analytic Jacobian (:mod:`.plant_jacobian`), :class:`~.plant_model.Plant`
(equilibrium, reference simulation), linearisation and transmissibility
(:mod:`.linearize`, :mod:`.frequency_response`), the full plant's functions
for the ROS2 stepper (:mod:`.integrator`, :mod:`.fixed_step`) and car files
(:mod:`.car_file`). Above :mod:`suspension.valve` and :mod:`suspension.rig`.
"""
