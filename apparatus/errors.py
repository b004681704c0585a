"""Root exception of the apparatus package."""


class ApparatusError(Exception):
    """Base class for every error an apparatus raises on purpose (bad input, bad state).

    Messages are one line and name the offending field, file or value.
    """
