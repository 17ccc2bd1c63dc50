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

    def cli_flags(self, skip=("task",)) -> list[str]:
        """The command-line flags that set every field (``--name value``; booleans
        ``--name`` / ``--no-name``): what ``ppnet train`` parses back into the same settings."""
        out = []
        for f in fields(self):
            if f.name in skip:
                continue
            v, flag = getattr(self, f.name), "--" + f.name.replace("_", "-")
            if isinstance(v, bool):
                out.append(flag if v else "--no-" + f.name.replace("_", "-"))
            else:
                out += [flag, repr(v) if isinstance(v, float) else str(v)]
        return out
