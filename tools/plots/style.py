"""Shared figure style for stockline plots."""
import matplotlib.pyplot as plt


def figure(w=7.0, h=4.5):
    fig, ax = plt.subplots(figsize=(w, h), dpi=130)
    ax.grid(True, alpha=0.3)
    return fig, ax


def save(fig, path):
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def attr(h, name, default=""):
    v = h.attrs.get(name, default)
    return v.decode() if isinstance(v, bytes) else v
