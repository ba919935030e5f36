"""The reduced valve: identified from the full one, and its plant for the RK4 stepper.

Steady states of the full valve (:mod:`.steady_state`), the reduced valve's
parameters and their identification (:mod:`.valve`), and the plant with the
reduced valve (:mod:`.plant`). Above :mod:`suspension.vehicle`.
"""
