"""Strapdown attitude simulation: noise generator, coning-corrected integrator, predicted drift.

See ``docs/drift.md``. Quaternions are Hamilton, scalar first ``[w, x, y, z]``, body to reference.
"""
