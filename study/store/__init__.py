"""The study store: one database per study under its output folder.

Callers use the :class:`~study.store.interface.Store` protocol; :func:`open_store`
returns the embedded SQLite implementation. A server database can implement the same
protocol later without touching callers.
"""

from study.store.interface import Store, TrialRow
from study.store.sqlite import DB_NAME, SQLiteStore, open_store

__all__ = ["DB_NAME", "SQLiteStore", "Store", "TrialRow", "open_store"]
