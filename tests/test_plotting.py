"""hybrid.plotting: the figures' one layout."""

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hybrid.plotting import tight  # noqa: E402


def _figure():
    fig, axes = plt.subplots(2, 2, figsize=(6, 4))
    t = np.linspace(0.0, 10.0, 400)
    for k, ax in enumerate(axes.flat):
        ax.plot(t, np.sin((k + 1) * t), label=f"sin {k + 1}t")
        ax.set_ylabel(f"a long label number {k}")
        ax.legend(fontsize=7)
    return fig


def _png(fig) -> bytes:
    out = io.BytesIO()
    fig.savefig(out, format="png", dpi=80)
    plt.close(fig)
    return out.getvalue()


def test_tight_gives_the_pixels_of_tight_layout_and_leaves_no_layout_engine():
    laid_out = _figure()
    laid_out.tight_layout()
    ours = _figure()
    tight(ours)
    assert ours.get_layout_engine() is None   # so savefig does not lay the figure out a second time
    plain = _figure()   # no layout at all: the labels overlap, so the comparison can tell layouts apart
    assert _png(ours) == _png(laid_out) != _png(plain)
