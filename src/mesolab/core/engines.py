"""States and engines: data apart from the algorithms that act on it (App. B.3).

A :class:`State` holds NumPy arrays and nothing else (positions, velocities, forces,
contact lists); an :class:`Engine` holds parameters and acts on a state once per step.
Swapping one time integrator or contact law for another is swapping one engine in the
list (App. B.2: "easily replace one with another version that does the same in a
different manner").
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from mesolab.errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    from mesolab.core.simulation import Simulation


class State:
    """Base of state containers: dataclasses whose fields are NumPy arrays or scalars.

    Subclasses are ``@dataclasses.dataclass``; :meth:`arrays` and :meth:`restore` give
    checkpoints every field without a subclass listing them again.
    """

    def arrays(self) -> dict[str, np.ndarray]:
        """Every field as an array (scalars as 0-d arrays), for a checkpoint."""
        return {field.name: np.asarray(getattr(self, field.name))
                for field in dataclasses.fields(self)}

    def restore(self, arrays: dict[str, np.ndarray]) -> None:
        """Set every field from ``arrays`` (as saved by :meth:`arrays`).

        Arrays are copied into fresh memory with the field's dtype; a missing field or a
        different dtype kind is a damaged or foreign checkpoint (:class:`InputError`).
        """
        for field in dataclasses.fields(self):
            if field.name not in arrays:
                raise InputError(f"checkpoint lacks the state field {field.name!r}")
            current = getattr(self, field.name)
            saved = np.asarray(arrays[field.name])
            if isinstance(current, np.ndarray):
                if saved.dtype.kind != current.dtype.kind or saved.ndim != current.ndim:
                    raise InputError(f"checkpoint field {field.name!r} has dtype {saved.dtype} "
                                     f"and {saved.ndim} dimensions, expected {current.dtype} "
                                     f"and {current.ndim}")
                setattr(self, field.name, np.array(saved, dtype=current.dtype))
            else:
                setattr(self, field.name, type(current)(saved.item()))


class Engine:
    """One algorithm applied to a state once per step (YADE's *Engine*).

    Subclasses implement :meth:`apply`. An engine that limits the explicit time step
    (a contact law, an element's stiffness) also implements :meth:`critical_time_step`;
    an engine that keeps data between steps (a servo's current velocity) exposes it
    through :meth:`arrays` / :meth:`restore` so checkpoints hold it.
    """

    def apply(self, state: State, simulation: Simulation) -> None:
        """Act on ``state`` for step ``simulation.step`` (time step ``simulation.time_step``)."""
        raise NotImplementedError(f"{type(self).__name__}.apply")

    def critical_time_step(self, state: State) -> float:
        """The largest stable time step this engine allows [s]; ``inf`` if it sets none."""
        return float("inf")

    def arrays(self) -> dict[str, np.ndarray]:
        """The engine's own data that a checkpoint must keep (none by default)."""
        return {}

    def restore(self, arrays: dict[str, np.ndarray]) -> None:
        """Set the engine's own data from a checkpoint (see :meth:`arrays`)."""
