"""What a coupled run raises and warns."""

from __future__ import annotations

from ..fmu import ModelError

__all__ = ["CouplingError", "CouplingStepWarning"]


class CouplingError(ModelError):
    """The coupled run blew up or an FMU refused a call; the message says when and why."""


class CouplingStepWarning(UserWarning):
    """The communication step is too long for the drivetrain's torsional modes."""
