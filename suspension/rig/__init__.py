"""The seed paper's test rig (Fig. 9): the valve on a hose and throttle, its experiments.

The rig and its reference solution (:mod:`.test_rig`), the step and
quasi-static experiments (:mod:`.experiments`), their measures (settling
time, dead zone, linearity, hysteresis: :mod:`.response_measures`) and
figures like the paper's (:mod:`.plotting`). Above :mod:`suspension.valve`.
"""
