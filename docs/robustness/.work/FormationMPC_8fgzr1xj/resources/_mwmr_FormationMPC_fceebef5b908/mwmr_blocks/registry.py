"""The names of the wheel control laws, once.

Parameter validation (:mod:`mwmr_blocks.params`), the factory (:data:`mwmr_blocks.controllers.LAWS`, which checks
at import that it implements exactly these) and the command line's choices read them here; an unknown name is an
error everywhere, never a fallback.  (The QP back ends' registry is :data:`mwmr_blocks.qp.BACKENDS`, name -> class.)
"""

#: Wheel control laws: ESO-ASMC (37)-(42), SMC (45), RATSMC (46).
CONTROL_LAWS = ("eso-asmc", "smc", "ratsmc")
