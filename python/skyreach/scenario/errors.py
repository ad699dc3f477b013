"""The error of a scenario key, and the helpers that word the value or the key it is about."""

from __future__ import annotations

import difflib


class ScenarioError(ValueError):
    """A scenario key or value is invalid. The message starts with the dotted key, as the C++
    core's errors do: ``"plant.mass: expected a number, got 'heavy' (str)"``."""

    def __init__(self, key: str, message: str, source: str | None = None) -> None:
        #: The dotted key ("plant.mass"), or "" when the error is not about one key.
        self.key = key
        #: What is wrong, without the key.
        self.detail = message
        #: Where the value came from: a file path, "--set", "overrides", or None.
        self.source = source
        text = f"{key}: {message}" if key else message
        if source:
            text += f" [in {source}]"
        super().__init__(text)


def describe(v: object) -> str:
    """A value as an error quotes it: its repr (cut at 60 characters) and its type."""
    text = repr(v)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{text} ({type(v).__name__})"


def unknown(name: str, valid: list[str], what: str, noun: str = "key", prefix: str = "") -> str:
    """The message for an unknown name: the closest valid one, if any, and the valid ones."""
    close = difflib.get_close_matches(name, valid, n=1, cutoff=0.6)
    hint = f" (did you mean '{prefix}{close[0]}'?)" if close else ""
    return f"unknown {noun}{hint}; valid {what} are: {', '.join(valid)}"
