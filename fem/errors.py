"""Exceptions a designer can act on.

Every error raised for bad input says *what* is wrong, *where* (file, line,
field, part or joint) and *what to do*.  The CLI turns :class:`InputError` and
its subclasses into exit status 2 with the message and nothing written.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad input: a case file, a mesh, a set name, a parameter.

    Args:
        what: the problem, one sentence.
        where: location, e.g. ``"cases/a.yaml:12 (parts[0].material)"``.
        fix: what to change.
    """

    def __init__(self, what: str, where: str | None = None, fix: str | None = None):
        self.what, self.where, self.fix = what, where, fix
        parts = [f"{where}: {what}" if where else what]
        if fix:
            parts.append(f"  -> {fix}")
        super().__init__("\n".join(parts))


class ConstraintConflict(InputError):
    """A DOF claimed by two constraints, or a support on an eliminated DOF."""


class MechanismError(InputError):
    """The constrained stiffness is singular: some part or joint can still move freely."""


class SolverError(RuntimeError):
    """A solver failed or its self-checks (residual, equilibrium) are off."""
