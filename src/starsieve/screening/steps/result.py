"""What a screening step returns."""

from __future__ import annotations

from dataclasses import dataclass, field

from ...catalog import Catalog


@dataclass(frozen=True)
class StepResult:
    """``name`` of the step, the ``catalog`` it kept, and its ``record`` (JSON-ready dict)."""

    name: str
    catalog: Catalog
    record: dict = field(default_factory=dict)
