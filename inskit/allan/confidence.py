"""Confidence levels shared by the library and the CLI.

Kept in a module of its own, with no import beyond the standard library, so that the command line
can show the library's default in ``--help`` without loading numpy or scipy.
"""

from __future__ import annotations

__all__ = ["ONE_SIGMA"]

#: erf(1/sqrt(2)): the two-sided level of a 1-sigma interval, the default confidence everywhere
ONE_SIGMA = 0.6826894921370859
