"""Fabrication: specimen layout and trimming, STL print sets, DXF fixture, previews.

Imports the core (documents, geometry); heavy libraries (trimesh, ezdxf,
matplotlib) are imported inside the exporters that need them.
"""

from .dxf import dxf_text, entity_counts, to_dxf
from .frame import LoadingFrame, loading_frame, rectangular_period
from .layout import (DEFAULT_MIN_PIECE_MM, MAX_JITTER_MM, bill_of_materials, cells_for_size, check_jitter,
                     make_specimen, perturbed_specimen, snug_size)
from .preview import to_png, to_svg
from .shapes import PartShape, part_polygon, part_shapes
from .stl import DEFAULT_TRAY_MM, PrintSet, assembled_mesh, layout_plates, print_set, prism, to_stl
from .tessellation import DEFAULT_CHORD_ERROR_MM, segments_for
from .trimming import classify, disc_box_area, piece_outline, segment_area

__all__ = [
    "make_specimen", "perturbed_specimen", "check_jitter", "MAX_JITTER_MM", "snug_size", "cells_for_size", "bill_of_materials",
    "DEFAULT_MIN_PIECE_MM",
    "LoadingFrame", "loading_frame", "rectangular_period",
    "classify", "disc_box_area", "segment_area", "piece_outline",
    "DEFAULT_CHORD_ERROR_MM", "segments_for", "PartShape", "part_shapes", "part_polygon",
    "print_set", "PrintSet", "prism", "to_stl", "layout_plates", "assembled_mesh", "DEFAULT_TRAY_MM",
    "to_dxf", "dxf_text", "entity_counts", "to_svg", "to_png",
]
