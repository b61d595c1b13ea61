"""Helpers for tests that look at a real Blender window."""

import os

import bpy


def view3d_area():
    """(window, area, region) of the largest 3D View in the window."""
    window = bpy.context.window_manager.windows[0]
    areas = [a for a in window.screen.areas if a.type == "VIEW_3D"]
    area = max(areas, key=lambda a: a.width * a.height)
    region = next(r for r in area.regions if r.type == "WINDOW")
    return window, area, region


def redraw(times=1):
    """Draw the whole window now (synchronously), `times` times."""
    bpy.ops.wm.redraw_timer(type="DRAW_WIN_SWAP", iterations=times)


def screenshot_area(name):
    """PNG screenshot of the 3D View area; returns its path."""
    window, area, _region = view3d_area()
    path = os.path.join(os.environ["STRATA_SCREENSHOTS"], name)
    with bpy.context.temp_override(window=window, area=area):
        bpy.ops.screen.screenshot_area(filepath=path)
    return path


def image_stats(path):
    """(width, height, distinct colours among sampled pixels, mean brightness) of an image file."""
    image = bpy.data.images.load(path, check_existing=False)
    try:
        width, height = image.size
        pixels = image.pixels[:]
    finally:
        bpy.data.images.remove(image)
    step = max(1, (width * height) // 20000) * 4
    samples = {tuple(round(c, 2) for c in pixels[i : i + 3]) for i in range(0, len(pixels), step)}
    mean = sum(pixels[0::4][:: step // 4]) / max(1, len(pixels[0::4][:: step // 4]))
    return width, height, len(samples), mean


def sidebar_region(area):
    return next((r for r in area.regions if r.type == "UI"), None)


def area_pixels(area):
    """The pixels of ``area`` as drawn now (a screenshot of it, read back), for comparisons."""
    window = bpy.context.window_manager.windows[0]
    path = os.path.join(os.environ["STRATA_SCREENSHOTS"], "area_pixels.png")
    redraw(1)
    with bpy.context.temp_override(window=window, area=area):
        bpy.ops.screen.screenshot_area(filepath=path)
    image = bpy.data.images.load(path, check_existing=False)
    try:
        return image.pixels[:]
    finally:
        bpy.data.images.remove(image)
