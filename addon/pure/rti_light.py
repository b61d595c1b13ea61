# SPDX-License-Identifier: GPL-3.0-or-later
"""The RTI light direction without ``bpy``: angles, and the hemisphere widget's mapping.

Directions are in the RTI image frame (+x right, +y up, +z towards the camera; docs/rti.md).
The hemisphere widget shows the hemisphere seen from above, as RTI viewers do: a disc whose
centre is the light straight above the surface (elevation 90 degrees) and whose rim is the
horizon. A point (x, y) of the disc, in units of its radius, is the light (x, y, sqrt(1 - r^2));
points outside the disc stay on the rim.
"""

import math


def light_from_angles(azimuth, elevation):
    """Unit light direction from an azimuth (radians, counter-clockwise from +x) and an
    elevation above the image plane."""
    c = math.cos(elevation)
    return (c * math.cos(azimuth), c * math.sin(azimuth), math.sin(elevation))


def angles_from_light(light):
    """(azimuth, elevation) in radians of a light direction (z below 0 counts as the horizon)."""
    x, y, z = light
    z = max(0.0, z)
    length = math.sqrt(x * x + y * y + z * z)
    if length < 1e-12:
        return 0.0, math.pi / 2
    return math.atan2(y, x), math.asin(min(1.0, z / length))


def widget_to_angles(x, y):
    """(azimuth, elevation) of the widget point (x, y), in units of the disc's radius from its
    centre (+x right, +y up on screen)."""
    r = math.hypot(x, y)
    azimuth = math.atan2(y, x) if r > 1e-12 else 0.0
    elevation = math.acos(min(1.0, r))  # r >= 1: on the rim, the horizon
    return azimuth, elevation


def angles_to_widget(azimuth, elevation):
    """The widget point (units of the disc's radius) that shows the light (azimuth, elevation)."""
    r = math.cos(max(0.0, min(math.pi / 2, elevation)))
    return r * math.cos(azimuth), r * math.sin(azimuth)


def readout(azimuth, elevation):
    """The widget's text for a light direction."""
    return f"Azimuth {math.degrees(azimuth) % 360.0:.0f}\u00b0  Elevation {math.degrees(elevation):.0f}\u00b0"
