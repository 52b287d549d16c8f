"""Helpers shared by tests of several layers."""

#: Outputs that are not a function of the state (wall-clock solve time): left out of equality checks.
EXCLUDED = ("qp_solve_time",)


def comparable(result):
    """The recorded data of a run (time first) without the :data:`EXCLUDED` columns."""
    keep = [i for i, c in enumerate(result.columns) if not c.endswith(EXCLUDED)]
    return result.data[:, [0] + [1 + i for i in keep]]
