"""STL print sets (trimesh): one mesh per distinct shape, build plates, the assembled specimen.

Every part is a prism: its tessellated outline (convex, so a fan triangulation
is exact) extruded by the design's thickness T with
``trimesh.creation.extrude_triangulation``; the volume is the outline's area × T.
Copies on a plate or in the assembly are translations of one template mesh, so
a large specimen costs one numpy broadcast per shape, not one mesh per part.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..documents import Specimen
from ..errors import InputError
from .shapes import PartShape, part_polygon, part_shapes
from .tessellation import DEFAULT_CHORD_ERROR_MM, check_chord_error, circle_polygon, max_chord_error, segments_for

__all__ = [
    "DEFAULT_TRAY_MM", "DEFAULT_SPACING_MM", "DEFAULT_MARGIN_MM", "Plate", "PrintSet",
    "prism", "to_stl", "print_set", "layout_plates", "plate_instances", "plate_mesh",
    "assembled_instances", "assembled_mesh", "instances_mesh", "MAX_TRIANGLES", "check_triangle_budget",
    "check_print_chord_error", "default_chord_error",
]

#: Objet Connex 260 class build tray (mm), the printer family of the paper.
DEFAULT_TRAY_MM = (255.0, 252.0)
#: Gap between parts on a plate (mm): room for support material removal.
DEFAULT_SPACING_MM = 3.0
#: Free border of the tray (mm).
DEFAULT_MARGIN_MM = 5.0
#: The most triangles a print set may hold (plates and assembly): at 50 bytes each in binary
#: STL, 1e7 are 500 MB of files; the paper's specimen at the default 16 µm needs about 4e4.
MAX_TRIANGLES = 10_000_000


def check_print_chord_error(specimen: Specimen, chord_error_mm: float, name: str = "chord error") -> float:
    """``tessellation.check_chord_error`` against the specimen's smallest part: every printed
    circle keeps at least MIN_PRINT_SEGMENTS facets."""
    return check_chord_error(chord_error_mm, min(p.radius for p in specimen.parts), name)


def default_chord_error(specimen: Specimen) -> float:
    """The printer's resolution (``DEFAULT_CHORD_ERROR_MM``), or finer where the specimen's smallest
    discs would otherwise get too few facets."""
    return min(DEFAULT_CHORD_ERROR_MM, max_chord_error(min(p.radius for p in specimen.parts)))


def check_triangle_budget(specimen: Specimen, chord_error_mm: float) -> int:
    """About how many triangles the print set of ``specimen`` holds at ``chord_error_mm``: each
    part a prism of 4n triangles (n = ``segments_for`` its radius), once on a plate and once in
    the assembly.  ``InputError`` naming the chord error, the estimate and ``MAX_TRIANGLES``
    above it, before any tessellation."""
    n = 8 * sum(segments_for(p.radius, chord_error_mm) for p in specimen.parts)
    if n > MAX_TRIANGLES:
        # n grows as 1/sqrt(chord error) (segments_for), so this error brings it to the limit
        coarsest = chord_error_mm * (n / MAX_TRIANGLES) ** 2
        raise InputError(f"chord error = {chord_error_mm:g} mm would tessellate the {len(specimen.parts)} parts into "
                         f"about {n:.3g} triangles, above the limit of {MAX_TRIANGLES:,}; valid: a chord error "
                         f"of at least {coarsest:.2g} mm for this specimen (default {DEFAULT_CHORD_ERROR_MM})")
    return n


def fan_faces(k: int) -> np.ndarray:
    """(k − 2, 3) int: fan triangulation of a convex k-gon from vertex 0."""
    i = np.arange(1, k - 1)
    return np.column_stack([np.zeros_like(i), i, i + 1])


def prism(polygon: np.ndarray, thickness: float):
    """Watertight ``trimesh.Trimesh``: the convex ``polygon`` (k, 2) mm extruded by ``thickness``."""
    import trimesh

    return trimesh.creation.extrude_triangulation(polygon, fan_faces(len(polygon)), thickness)


def _copies(vertices: np.ndarray, faces: np.ndarray, offsets: np.ndarray):
    """Vertices and faces of ``len(offsets)`` translated copies of one mesh."""
    k = len(offsets)
    v = (vertices[None, :, :] + offsets[:, None, :]).reshape(-1, 3)
    f = (faces[None, :, :] + (np.arange(k) * len(vertices))[:, None, None]).reshape(-1, 3)
    return v, f


def _mesh_of(pieces):
    import trimesh

    if not pieces:
        return trimesh.Trimesh()
    vs, fs, base = [], [], 0
    for v, f in pieces:
        vs.append(v)
        fs.append(f + base)
        base += len(v)
    return trimesh.Trimesh(np.concatenate(vs), np.concatenate(fs), process=False)


_STL_DTYPE = np.dtype([("normal", "<f4", (3,)), ("vertices", "<f4", (9,)), ("attr", "<u2")])
_STL_HEADER = b"granular print set, binary STL, units mm".ljust(80, b" ")
_CHUNK_TRIANGLES = 1 << 18  # scratch of 2¹⁸ float64 triangles (19 MB), reused


def _as_instances(mesh) -> list:
    return [(mesh, np.zeros((1, 3)))] if hasattr(mesh, "faces") else list(mesh)


def _n_triangles(instances) -> int:
    return sum(len(m.faces) * len(off) for m, off in instances)


def _fill_stl(data: np.ndarray, instances) -> None:
    """Write the STL records of ``instances`` into the structured array ``data``.

    Each template's float64 triangles are translated chunk by chunk in a reused
    scratch array and rounded to float32 once (as trimesh does for one mesh);
    a translation keeps the face normals, so they are broadcast.
    """
    start = 0
    scratch = None
    for m, off in instances:
        tri = np.asarray(m.triangles, dtype=np.float64).reshape(-1, 9)
        nrm = np.asarray(m.face_normals, dtype=np.float32)
        off9 = np.tile(np.asarray(off, dtype=np.float64), 3)
        per = max(1, _CHUNK_TRIANGLES // len(tri))
        if scratch is None or scratch.shape[1] != len(tri) or len(scratch) < min(per, len(off9)):
            scratch = np.empty((min(per, len(off9)), len(tri), 9))
        for c0 in range(0, len(off9), per):
            c1 = min(c0 + per, len(off9))
            k = c1 - c0
            block = data[start:start + k * len(tri)].reshape(k, len(tri))
            np.add(tri[None], off9[c0:c1, None, :], out=scratch[:k])
            block["vertices"] = scratch[:k]
            block["normal"] = nrm[None]
            block["attr"] = 0
            start += k * len(tri)


def to_stl(mesh) -> bytes:
    """Binary STL (mm) of a trimesh mesh, or of instances ``[(template mesh, offsets (k, 3)), ...]``.

    The bytes equal what ``trimesh`` writes for the concatenated mesh (tested);
    instances make a plate of thousands of parts one broadcast per shape.
    """
    instances = _as_instances(mesh)
    total = _n_triangles(instances)
    data = np.empty(total, dtype=_STL_DTYPE)
    _fill_stl(data, instances)
    return _STL_HEADER + np.uint32(total).tobytes() + data.tobytes()


class _StlBuffer:
    """One STL buffer reused for a sequence of files (fresh memory is what costs on big sets)."""

    def __init__(self):
        self.data = np.empty(0, dtype=_STL_DTYPE)

    def render(self, instances) -> memoryview:
        total = _n_triangles(instances)
        if len(self.data) < total + 2:
            self.data = np.empty(total + 2, dtype=_STL_DTYPE)
        raw = self.data.view(np.uint8)
        body = raw[84:84 + 50 * total].view(_STL_DTYPE)  # 84 = 50 + 34: records start at byte 84
        _fill_stl(body, instances)
        raw[:80] = np.frombuffer(_STL_HEADER, np.uint8)
        raw[80:84] = np.frombuffer(np.uint32(total).tobytes(), np.uint8)
        return memoryview(raw[:84 + 50 * total])


@dataclass(frozen=True)
class Plate:
    """One build plate of one material: ``placements`` rows (shape index, x, y) in mm."""

    material: str
    index: int
    placements: np.ndarray  # (m, 3) float: shape index, x, y of the bounding box's corner


@dataclass
class PrintSet:
    """The print files of a specimen, built lazily so a huge set never sits in memory at once."""

    specimen: Specimen
    shapes: list[PartShape]
    templates: list  # trimesh.Trimesh per shape
    plates: list[Plate]
    chord_error_mm: float
    tray_mm: tuple[float, float]
    spacing_mm: float
    segments: dict[str, int] = field(default_factory=dict)

    def file_names(self) -> list[str]:
        names = [f"{s.material}/{s.name}.stl" for s in self.shapes]
        names += [f"{p.material}/plate_{p.index:02d}.stl" for p in self.plates]
        return names + ["specimen_assembled.stl"]

    def files(self):
        """Yield ``(relative path, STL data)`` one file at a time, in ``file_names`` order.

        The data of the plates and the assembly is a memoryview into one reused
        buffer: write (or copy) it before asking for the next file.
        """
        for s, m in zip(self.shapes, self.templates):
            yield f"{s.material}/{s.name}.stl", to_stl(m)
        buf = _StlBuffer()
        for p in self.plates:
            yield f"{p.material}/plate_{p.index:02d}.stl", buf.render(plate_instances(self, p))
        yield "specimen_assembled.stl", buf.render(assembled_instances(self.specimen, self.chord_error_mm))

    def summary(self) -> dict:
        """What was made, for ``--json`` and the manifest."""
        return {
            "chord_error_mm": self.chord_error_mm,
            "segments_per_circle": self.segments,
            "tray_mm": list(self.tray_mm),
            "spacing_mm": self.spacing_mm,
            "shapes": [{"file": f"{s.material}/{s.name}.stl", "material": s.material, "shape": s.shape,
                        "count": s.count, "height_mm": s.height_mm, "segments": s.segments,
                        "volume_mm3": float(m.volume)} for s, m in zip(self.shapes, self.templates)],
            "plates": [{"file": f"{p.material}/plate_{p.index:02d}.stl", "material": p.material,
                        "parts": int(len(p.placements))} for p in self.plates],
        }


def layout_plates(shapes: list[PartShape], tray_mm=DEFAULT_TRAY_MM, spacing_mm: float = DEFAULT_SPACING_MM,
                  margin_mm: float = DEFAULT_MARGIN_MM) -> list[Plate]:
    """Shelf packing of every copy of every shape, per material, onto as many trays as needed.

    Shapes are placed tallest first in rows (shelves) left to right; a new plate is
    started when the next shelf does not fit.  Raises ``InputError`` when one part
    is larger than the usable tray.
    """
    tw, th = (float(t) for t in tray_mm)
    for name, v in (("tray width", tw), ("tray depth", th)):
        if not math.isfinite(v) or v <= 0:
            raise InputError(f"{name} = {v:g} mm must be a positive length")
    if not (math.isfinite(spacing_mm) and spacing_mm >= 0):
        raise InputError(f"spacing = {spacing_mm:g} mm; valid: a gap between parts ≥ 0 mm (default {DEFAULT_SPACING_MM:g})")
    uw, uh = tw - 2 * margin_mm, th - 2 * margin_mm
    plates: list[Plate] = []
    by_material: dict[str, list[int]] = {}
    for i, s in enumerate(shapes):
        by_material.setdefault(s.material, []).append(i)
    for material, idx in by_material.items():
        idx = sorted(idx, key=lambda i: -shapes[i].size[1])
        rows: list[list[float]] = []
        x = y = shelf = 0.0
        index = 1
        for i in idx:
            w, h = shapes[i].size
            if w > uw or h > uh:
                raise InputError(f"a {shapes[i].name} part ({w:.1f} × {h:.1f} mm) does not fit the usable "
                                 f"tray {uw:.1f} × {uh:.1f} mm (tray {tw:g} × {th:g} mm, margin {margin_mm:g})")
            for _ in range(shapes[i].count):
                if x + w > uw + 1e-9:  # next shelf
                    x, y, shelf = 0.0, y + shelf + spacing_mm, 0.0
                if y + h > uh + 1e-9:  # next plate
                    plates.append(Plate(material, index, np.asarray(rows, float)))
                    index += 1
                    rows, x, y, shelf = [], 0.0, 0.0, 0.0
                rows.append([i, margin_mm + x, margin_mm + y])
                x += w + spacing_mm
                shelf = max(shelf, h)
        if rows:
            plates.append(Plate(material, index, np.asarray(rows, float)))
    return plates


def plate_instances(pset: PrintSet, plate: Plate) -> list:
    """The parts of one plate as instances ``[(template mesh, offsets (k, 3) mm), ...]``."""
    out = []
    for i in np.unique(plate.placements[:, 0]).astype(int):
        rows = plate.placements[plate.placements[:, 0] == i]
        out.append((pset.templates[i], np.column_stack([rows[:, 1], rows[:, 2], np.zeros(len(rows))])))
    return out


def assembled_instances(specimen: Specimen, chord_error_mm: float = DEFAULT_CHORD_ERROR_MM) -> list:
    """Every part in place (specimen coordinates, z from 0 to T) as instances.

    Full discs share one template per radius; each trimmed piece is its own mesh
    (they are few: they line the walls).
    """
    out = []
    t = specimen.thickness_mm
    full: dict[float, list] = {}
    for p in specimen.parts:
        if p.shape == "full":
            full.setdefault(p.radius, []).append(p.centre)
        else:
            out.append((prism(part_polygon(p, chord_error_mm), t), np.zeros((1, 3))))
    for radius, centres in full.items():
        m = prism(circle_polygon(radius, segments_for(radius, chord_error_mm)), t)
        c = np.asarray(centres)
        out.append((m, np.column_stack([c, np.zeros(len(c))])))
    return out


def instances_mesh(instances):
    """One ``trimesh.Trimesh`` of instances (each part a separate closed body), for checks and 3MF."""
    return _mesh_of([_copies(np.asarray(m.vertices), np.asarray(m.faces), np.asarray(off, float))
                     for m, off in instances])


def plate_mesh(pset: PrintSet, plate: Plate):
    """All parts of one plate as one mesh."""
    return instances_mesh(plate_instances(pset, plate))


def assembled_mesh(specimen: Specimen, chord_error_mm: float = DEFAULT_CHORD_ERROR_MM):
    """Every part in place as one mesh, for viewing."""
    return instances_mesh(assembled_instances(specimen, chord_error_mm))


def print_set(specimen: Specimen, chord_error_mm: float = DEFAULT_CHORD_ERROR_MM,
              tray_mm=DEFAULT_TRAY_MM, spacing_mm: float = DEFAULT_SPACING_MM,
              margin_mm: float = DEFAULT_MARGIN_MM) -> PrintSet:
    """Shapes, template meshes and plate layouts of a specimen (meshes of plates are built on demand)."""
    check_print_chord_error(specimen, chord_error_mm)
    check_triangle_budget(specimen, chord_error_mm)
    shapes = part_shapes(specimen, chord_error_mm)
    for s in shapes:
        # a damaged outline (a NaN or infinite point) would give an empty or broken prism
        if len(s.polygon) < 3 or not np.isfinite(s.polygon).all():
            pid = specimen.parts[int(s.members[0])].id
            raise InputError(f"part {pid} ({s.name}) has an outline with a non-finite point or fewer than 3 "
                             "points; the specimen document is damaged: write it again with 'granular specimen'")
    if not math.isfinite(specimen.thickness_mm) or specimen.thickness_mm <= 0:
        raise InputError(f"specimen thickness_mm = {specimen.thickness_mm} is not a positive length; "
                         "the specimen document is damaged: write it again with 'granular specimen'")
    templates = [prism(s.polygon, specimen.thickness_mm) for s in shapes]
    plates = layout_plates(shapes, tray_mm, spacing_mm, margin_mm)
    segments = {}
    for s in shapes:
        segments.setdefault(s.material, s.segments)
    return PrintSet(specimen, shapes, templates, plates, chord_error_mm, tuple(tray_mm), spacing_mm, segments)
