"""The size of a written figure read back from its file's own header: a PNG's IHDR chunk (pixels), a PDF's
MediaBox and an SVG's width and height (points, 72 to the inch).  A file of the figure's size is that figure
written, not merely some image."""

import re
import struct

import pytest

from rotorgen.runtime.present.plots import DPI

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def size_inches(path, dpi):
    """(width, height) in inches of the figure in ``path`` (PNG at ``dpi``, PDF or SVG)."""
    data = path.read_bytes()
    if data.startswith(PNG_MAGIC):
        width, height = struct.unpack(">II", data[16:24])  # IHDR, the first chunk (PNG spec §11.2.2)
        return width / dpi, height / dpi
    if data.startswith(b"%PDF"):
        box = re.search(rb"/MediaBox\s*\[\s*0\s+0\s+([\d.]+)\s+([\d.]+)\s*\]", data)
        return float(box[1]) / 72, float(box[2]) / 72
    if data.startswith(b"<?xml"):
        svg = re.search(rb'<svg[^>]*\swidth="([\d.]+)pt"\s+height="([\d.]+)pt"', data)
        return float(svg[1]) / 72, float(svg[2]) / 72
    raise AssertionError(f"{path.name}: not a PNG, PDF or SVG file")


def assert_figure_file(path, fig):
    """The file at ``path`` holds ``fig``: a PNG of its size in pixels at the plots' DPI (read from the PNG's own
    header), not merely some image."""
    assert size_inches(path, DPI) == pytest.approx(tuple(fig.get_size_inches()), abs=1 / DPI), path.name


def branch_points(fig):
    """(x, y) of the marker line a branch plot draws through every point of its branch (speed in rpm, µm)."""
    (points,) = [line for line in fig.axes[0].get_lines() if line.get_marker() == "." and line.get_linestyle() == "None"]
    return points.get_xdata(), points.get_ydata()
