"""Analysis: the seeds' statistics, figures and reports, computed from stored study data alone."""
