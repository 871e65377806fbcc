"""The one error type for bad input: a configuration problem named by file, key and rule."""

from __future__ import annotations

_NO_VALUE = object()


class ConfigError(Exception):
    """Bad configuration: ``source: key: rule (got value); did you mean 'x'?`` on one line."""

    def __init__(
        self,
        source: str,
        key: str,
        rule: str,
        value: object = _NO_VALUE,
        suggestion: str | None = None,
    ):
        self.source = str(source)
        self.key = key
        self.rule = rule
        self.value = value
        self.suggestion = suggestion
        super().__init__(str(self))

    def __str__(self) -> str:
        text = (
            f"{self.source}: {self.key}: {self.rule}" if self.key else f"{self.source}: {self.rule}"
        )
        if self.value is not _NO_VALUE:
            text += f" (got {self.value!r})"
        if self.suggestion:
            text += f"; did you mean '{self.suggestion}'?"
        return text.replace("\n", " ")
