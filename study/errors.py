"""Root exceptions of the study package; the CLI turns them into one-line messages."""

from __future__ import annotations


class StudyError(Exception):
    """Base class for every error ``study`` raises on purpose."""


class ProtocolError(StudyError):
    """A protocol file that does not load or validate.

    Attributes:
        problems: one line per problem, each naming the file, the line (YAML) and the
            field path.
    """

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class StoreError(StudyError):
    """A study store that cannot be opened, migrated or written as asked."""
