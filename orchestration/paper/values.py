"""The paper's Tables 2 and 3 (wheels 1..4), as transcribed in ``shared/spec/PAPER.md``; the metrics' names are
:mod:`mwmr_blocks.metrics`' (``TABLE3``, ``TABLE2``), the controllers those of the tables, in the paper's order."""

from mwmr_blocks import metrics as M

TABLE3_METRICS = M.TABLE3
TABLE2_METRICS = M.TABLE2

TABLE3 = {
    "eso-asmc": {"IAVE": (0.08, 1.21, 1.47, 0.10), "ISVE": (0.01, 1.03, 1.46, 0.02),
                 "IAAE": (0.08, 0.50, 0.69, 0.08), "ISAE": (0.00, 0.13, 0.28, 0.00)},
    "ratsmc": {"IAVE": (0.48, 2.14, 2.39, 0.55), "ISVE": (0.01, 1.82, 2.25, 0.03),
               "IAAE": (2.01, 2.85, 3.04, 2.05), "ISAE": (0.06, 0.24, 0.38, 0.07)},
    "smc": {"IAVE": (4.44, 5.74, 5.81, 4.75), "ISVE": (0.31, 1.51, 1.62, 0.38),
            "IAAE": (21.0, 21.6, 21.8, 20.9), "ISAE": (7.19, 7.45, 7.78, 7.09)},
}

#: The controllers of Table 3 in the paper's order (every comparison runs these).
CONTROLLERS = tuple(TABLE3)

TABLE2 = {
    "eso-asmc": {"convergence_time": (0.70, 0.80, 1.60, 1.90), "IAE": (1.38, 1.38, 1.73, 1.73),
                 "ISE": (0.03, 0.03, 0.29, 0.29)},
    "ratsmc": {"convergence_time": (4.10, 5.70, 5.50, 3.80), "IAE": (3.77, 14.4, 19.1, 4.28),
               "ISE": (0.28, 82.7, 152.0, 0.79)},
}
#: The controllers of Table 2 (SMC has no observer).
TABLE2_CONTROLLERS = tuple(TABLE2)
