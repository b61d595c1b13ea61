# SPDX-License-Identifier: GPL-3.0-or-later
"""The layer model without Blender: ordering, default tints, the weight rule.

Nothing here imports bpy, so it is tested with plain Python.
"""

MAX_LAYERS = 64

# distinct, print-friendly tints for layers 0, 1, 2, ... (outermost first)
PALETTE = (
    (0.90, 0.62, 0.28),  # ochre
    (0.25, 0.55, 0.85),  # blue
    (0.85, 0.25, 0.30),  # red
    (0.35, 0.70, 0.35),  # green
    (0.60, 0.40, 0.80),  # violet
    (0.95, 0.85, 0.30),  # yellow
    (0.30, 0.75, 0.75),  # teal
    (0.80, 0.45, 0.65),  # pink
)


def default_tint(index):
    """Tint of the layer at ``index``: the palette repeats, slightly darker each round."""
    base = PALETTE[index % len(PALETTE)]
    shade = 0.8 ** (index // len(PALETTE))
    return tuple(round(c * shade, 4) for c in base)


def order_outermost_first(volumes):
    """Indices of ``volumes`` (one enclosed or bounding volume per object) sorted so that the
    largest comes first: for nested solids the outermost encloses the most volume. Ties keep
    their given order so the result is stable."""
    return sorted(range(len(volumes)), key=lambda i: (-volumes[i], i))


def weights(highlighted, v_alpha):
    """The layer view's weight of each layer (ARCHITECTURE.md §4, Rule (weights)).

    ``highlighted`` is one bool per layer. With d highlighted of k layers, a highlighted layer
    gets v_alpha / d and any other (1 - v_alpha) / (k - d); with d = 0 or d = k all are equal.
    """
    k = len(highlighted)
    if k == 0:
        return []
    d = sum(1 for h in highlighted if h)
    if d in (0, k):
        return [1.0 / k] * k
    return [v_alpha / d if h else (1.0 - v_alpha) / (k - d) for h in highlighted]


def composite(colors, present, layer_weights):
    """Weighted mean of the present layers' colours (the weights renormalised over the present
    layers); None where no layer is present or their weights sum to 0 (uncovered pixel)."""
    total = sum(w for w, p in zip(layer_weights, present) if p)
    if total <= 0.0:
        return None
    channels = len(colors[0])
    return tuple(
        sum(w * c[i] for c, w, p in zip(colors, layer_weights, present) if p) / total for i in range(channels)
    )
