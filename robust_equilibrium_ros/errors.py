"""The package's exceptions (a leaf module: it imports nothing of the package).

Bad input raises the built-in ``ValueError`` naming the field; :class:`EquilibriumError`
says that a model could not give a trustworthy answer.
"""


class EquilibriumError(RuntimeError):
    """A model cannot give a trustworthy answer (solver, cdd or tracer numerical failure)."""
