"""hrcstudy: protocol files, counterbalanced schedules, resumable sessions, a SQLite store."""

__version__ = "0.1.0"
