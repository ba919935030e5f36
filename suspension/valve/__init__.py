"""The seed paper's pressure control valve and its supply: parameters, areas, equations.

Parameters (:mod:`.params`, Table 1 and every value the paper leaves open),
the flow areas of lands and poppet (:mod:`.geometry`, eqs. 10-13), the valve's
right-hand side (:mod:`.model`, eqs. 14-24 with the corrections of docs/model.md) and its
analytic Jacobian (:mod:`.jacobian`), the pump and relief valve (:mod:`.supply`)
and current commands (:mod:`.current_profile`). Imports :mod:`suspension.fluid`
and the numerics below it.
"""
