"""The names of the interchangeable parts, once: QP back ends and control laws.

Parameter validation (:mod:`mwmr_blocks.params`), the factories (:func:`mwmr_blocks.qp.make_backend`,
:data:`mwmr_blocks.controllers.LAWS`, which check at import that they implement exactly these) and the command
line's choices all read them here; an unknown name is an error everywhere, never a fallback.
"""

#: QP back ends of the MPC (24): OSQP (default), the paper's delayed projection network (25)-(28), the cvxpy
#: reference written from (23) and (20), and DAQP (optional package).
QP_BACKENDS = ("osqp", "dnn", "cvxpy", "daqp")

#: Wheel control laws: ESO-ASMC (37)-(42), SMC (45), RATSMC (46).
CONTROL_LAWS = ("eso-asmc", "smc", "ratsmc")
