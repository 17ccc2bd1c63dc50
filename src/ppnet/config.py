"""The dict round trip every settings dataclass shares: unknown keys raise, names stay the fields'."""

from __future__ import annotations

from dataclasses import asdict, fields


class DictConfig:
    """Mixin for a ``@dataclass`` of settings: ``from_dict`` (unknown keys raise ValueError naming
    them) and ``to_dict``."""

    @classmethod
    def from_dict(cls, d: dict):
        unknown = set(d) - {f.name for f in fields(cls)}
        if unknown:
            raise ValueError(f"unknown {cls.__name__} keys: {sorted(unknown)}")
        return cls(**d)

    def to_dict(self) -> dict:
        return asdict(self)
