"""Delimited text: the reader (:mod:`.reader`, any CSV/TSV layout to an ImuLog), its parser
(:mod:`.parse`) and the canonical-CSV writer the recorders use (:mod:`.writer`)."""

from .reader import read_csv
from .writer import CANONICAL_COLUMNS, CanonicalCsvWriter

__all__ = ["CANONICAL_COLUMNS", "CanonicalCsvWriter", "read_csv"]
