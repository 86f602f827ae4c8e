"""When recorders run: triggers on the step counter."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mesolab.errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    from mesolab.core.simulation import Simulation


@dataclass(frozen=True)
class Every:
    """Due every ``steps`` steps (after steps ``steps``, ``2 * steps``, ...)."""

    steps: int

    def __post_init__(self):
        if int(self.steps) != self.steps or self.steps < 1:
            raise InputError(f"Every.steps must be an integer >= 1 (got {self.steps!r})")

    def due(self, step: int) -> bool:
        """True when a recorder with this trigger runs after step ``step``."""
        return step % self.steps == 0


@dataclass(frozen=True)
class Recorder:
    """A callable ``record(simulation)`` and the trigger that says when to call it."""

    trigger: Every
    record: Callable[[Simulation], None]
