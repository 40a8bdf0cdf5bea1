"""The notebooks' budget switch: ``ULTRA_LITE_BUDGET=ci`` shrinks every run to seconds.

Each notebook's first cell reads it::

    BUDGET = budget()                          # "default", or "ci" under ULTRA_LITE_BUDGET=ci
    NUM_TASKS = BUDGET.pick(default=40, ci=3)  # the value for this budget

``default`` is what a student runs (each notebook in at most about three minutes on two cores);
``ci`` is what ``make test`` runs (all eleven together in about two minutes).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

BUDGET_ENV = "ULTRA_LITE_BUDGET"
BUDGETS = ("default", "ci")


@dataclass(frozen=True)
class Budget:
    name: str
    """``"default"`` or ``"ci"``."""

    @property
    def ci(self) -> bool:
        return self.name == "ci"

    def pick(self, default, ci):
        """``default`` at the default budget, ``ci`` under ``ULTRA_LITE_BUDGET=ci``."""
        return ci if self.ci else default

    def __str__(self) -> str:
        hint = "" if self.ci else f" (set {BUDGET_ENV}=ci for the seconds-long CI run)"
        return f"budget: {self.name}{hint}"

    __repr__ = __str__


def budget() -> Budget:
    """The budget named by ``ULTRA_LITE_BUDGET`` (unset or empty: ``default``)."""
    name = os.environ.get(BUDGET_ENV, "").strip().lower() or "default"
    if name not in BUDGETS:
        raise ValueError(f"{BUDGET_ENV}={name!r}: expected one of {BUDGETS}")
    return Budget(name)
