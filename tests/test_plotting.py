"""Tests of ch6.plotting: the style and the Scope helper."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ch6.plotting import label, scope, use_style  # noqa: E402


def test_style_and_scope():
    use_style()
    assert matplotlib.rcParams["figure.facecolor"] == "white"
    t = np.linspace(0, 1, 11)
    velocity = {"ODE4": np.ones(11), "exact": (t, np.ones(11), {"ls": "--"})}
    fig, axes = scope(t, {"Position": t, "Velocity": velocity},
                      units={"Position": "m", "Velocity": "m/s"})
    assert len(axes) == 2
    assert axes[0].get_ylabel() == "Position (m)" and axes[1].get_xlabel() == "Time (s)"
    assert axes[1].get_legend() is not None and axes[0].get_legend() is None
    plt.close(fig)


def test_label():
    assert label("Energy", "J") == "Energy (J)" and label("Ratio") == "Ratio"
