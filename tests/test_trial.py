"""Problems found by using inskit as a new user would (helper T's trial run), each pinned by a test."""

from __future__ import annotations

import pytest

import inskit


@pytest.fixture(scope="module")
def bundled_gyro_char():
    from inskit.io import bundled_log_path

    return inskit.characterize(inskit.load(bundled_log_path()), sensors="gyro")


def test_plot_legend_keys_only_what_the_panel_draws(bundled_gyro_char):
    """The bundled log has no K read-off on any gyro axis and a B minimum on y only: the legend
    must not key a K marker that is nowhere on the panel, and the dashed -1/2 line through N,
    which is drawn, must be keyed."""
    from inskit.report.plot import characterization_figure

    char = bundled_gyro_char
    (ax,) = characterization_figure(char).get_axes()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    has = {k: any(getattr(c.graphical, f).value is not None for c in char.channels)
           for k, f in (("N", "white"), ("B", "bias_instability"), ("K", "random_walk"))}
    assert has == {"N": True, "B": True, "K": False}  # what the bundled log shows (its report)
    assert ("K read at tau = 3 s" in labels) is has["K"]
    assert ("minimum (B x 0.664)" in labels) is has["B"]
    assert "N read at tau = 1 s" in labels
    assert "-1/2 line through N" in labels
