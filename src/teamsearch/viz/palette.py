"""One colour per robot, the same in every figure and animation.

Robots are coloured by their index in the team (rank order, leader first) with the
Okabe–Ito palette, which stays distinguishable for the common colour-vision deficiencies
(Okabe & Ito, "Color Universal Design", 2008); beyond eight robots it continues with
matplotlib's ``tab20``.
"""

from __future__ import annotations

from matplotlib import colormaps
from matplotlib.colors import to_hex

OKABE_ITO: tuple[str, ...] = (
    "#0072B2",  # blue
    "#D55E00",  # vermillion
    "#009E73",  # bluish green
    "#CC79A7",  # reddish purple
    "#E69F00",  # orange
    "#56B4E9",  # sky blue
    "#000000",  # black
    "#F0E442",  # yellow
)
"""The eight Okabe–Ito colours, in the order robots get them."""

TARGET_COLOR = "#E41A1C"
"""The true target's colour (a red that no robot uses)."""


def robot_color(index: int) -> str:
    """Hex colour of the robot at ``index`` in the team (0 = leader).

    >>> robot_color(0), robot_color(1)
    ('#0072B2', '#D55E00')
    >>> robot_color(8) == robot_color(8) != robot_color(9)
    True
    """
    if index < 0:
        raise ValueError(f"robot index must be >= 0, got {index}")
    if index < len(OKABE_ITO):
        return OKABE_ITO[index]
    tab = colormaps["tab20"]
    return str(to_hex(tab((index - len(OKABE_ITO)) % tab.N)))


def robot_colors(n: int) -> list[str]:
    """Colours of a team of ``n`` robots, leader first.

    >>> robot_colors(2)
    ['#0072B2', '#D55E00']
    """
    return [robot_color(i) for i in range(n)]


def series_color(index: int) -> str:
    """Colour of the ``index``-th data series (planners in bench plots): the robot palette."""
    return robot_color(index)
