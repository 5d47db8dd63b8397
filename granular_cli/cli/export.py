"""``granular export stl | dxf | preview``: print files, fixture drawing and preview of a specimen."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from .common import check_finite, console, print_json

__all__ = ["register", "export_app"]

export_app = typer.Typer(help="Write print files (STL), the fixture drawing (DXF) or a preview of a specimen.",
                         no_args_is_help=True)

_SPEC = typer.Argument(..., help="Specimen document (JSON) from `granular specimen`.")
_OUT = typer.Option(..., "--output", "-o", help="Folder to write into (created if missing).")
_FORCE = typer.Option(False, "--force", help="Overwrite existing files.")
_JSON = typer.Option(False, "--json", help="Print one JSON document instead of text.")


def _load(path: Path):
    from ..documents import load_document

    return load_document(path, expect=("specimen",))


#: the thickest fixture wall a drawing takes, mm (the paper's plate is 15 mm; the bolt holes are
#: spaced every 60 mm round it, so the drawing grows with the wall)
MAX_WALL_MM = 1000.0

#: file types an export writes inside its folder: an -o named like one of them is a file name
#: given where a folder is asked for (``-o fixture.dxf`` would make a folder "fixture.dxf")
_FILE_TYPES = (".dxf", ".stl", ".svg", ".png", ".json")


def _refuse_a_file(folder: Path) -> None:
    """An output folder that exists as a file, or is named as one, is refused (one line)."""
    from ..errors import OutputError

    if folder.exists() and not folder.is_dir():
        raise OutputError(f"output folder {str(folder)!r} is a file; give a folder")
    if not folder.exists() and folder.suffix.lower() in _FILE_TYPES:
        raise OutputError(f"--output {str(folder)!r} names a {folder.suffix} file, but -o is the folder the export "
                          f"writes its files into; valid: a folder name, e.g. {str(folder.with_suffix(''))!r}")


def _check_all(folder: Path, names, force: bool) -> list[Path]:
    """Refuse before any work or write when one target is not writable (no partial output)."""
    from ..files import check_writable

    _refuse_a_file(folder)
    return [check_writable(folder / n, force=force) for n in names]


def _write_all(output: Path, files: dict, force: bool) -> None:
    """Write ``files`` ({name: bytes}) into ``output`` all together or not at all (staging folder,
    then one rename each); the names were checked by ``_check_all`` before any work."""
    import os

    from ..bundle.folder import merge_into, put_in_place, staged

    target = Path(os.path.abspath(output))
    fresh = not target.exists()
    with staged(target, inside=not fresh, shown=str(output)) as staging:
        for name, data in files.items():
            (staging / name).write_bytes(data)
        if fresh:
            put_in_place(staging, target, force=False, reader=lambda doc: None, writer="granular export",
                         shown=str(output))
        else:
            merge_into(staging, target, force=force)


_STL_WRITER = "granular export stl"


def _write_stl_folder(output: Path, ps, summary: dict, force: bool) -> None:
    """All of a print set's files, or none: built in a staging folder, then put in place.

    A missing or empty ``output`` (or, with ``force``, one holding nothing but an earlier
    export's files, by its manifest) is replaced as a whole, so no stale plate survives.
    Without ``force`` a folder holding other files is written into, never over a file."""
    import hashlib

    from ..bundle.folder import check_target, merge_into, put_in_place, staged, stl_manifest_files
    from ..errors import OutputError

    names = summary["files"]
    _refuse_a_file(output)
    target = check_target(output, force=force, reader=stl_manifest_files, writer=_STL_WRITER, allow_merge=True)
    # without force an existing folder is empty or holds files of others (check_target): write beside them
    merge = not force and target.exists()
    if merge:
        for n in names:
            if (target / n).exists() or (target / n).is_symlink():
                raise OutputError(f"output {str(output / n)!r} exists, and {str(output)!r} holds files "
                                  f"{_STL_WRITER} did not write, so --force would not replace it: give another folder")
    with staged(target, inside=merge, shown=str(output)) as staging:
        sums = {}
        for name, data in ps.files():
            p = staging / name
            p.parent.mkdir(parents=True, exist_ok=True)
            with open(p, "wb") as fh:
                fh.write(data)
            sums[name] = hashlib.sha256(data).hexdigest()
        doc = {**summary, "sha256": sums}
        (staging / "manifest.json").write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
        if merge:
            merge_into(staging, target)
        else:
            put_in_place(staging, target, force=force, reader=stl_manifest_files, writer=_STL_WRITER,
                         shown=str(output))


def _parse_tray(text: str) -> tuple[float, float]:
    from ..errors import InputError

    try:
        w, h = (float(v) for v in text.lower().replace("×", "x").split("x"))
    except ValueError:
        raise InputError(f"--tray = {text!r} is not of the form WxH in mm (e.g. 255x252)") from None
    check_finite("--tray width", w, positive=True)
    check_finite("--tray depth", h, positive=True)
    return w, h


@export_app.command("stl")
def stl(
    specimen_file: Path = _SPEC, output: Path = _OUT,
    chord_error: float = typer.Option(0.016, "--chord-error", help="Largest chord error of circle facets, mm (printer resolution)."),
    tray: str = typer.Option("255x252", "--tray", help="Build tray WxH in mm (Objet Connex 260 class)."),
    spacing: float = typer.Option(3.0, "--spacing", help="Gap between parts on a plate, mm (≥ 0)."),
    force: bool = typer.Option(False, "--force", help="Replace the output folder of an earlier export stl "
                               "(refused if it holds anything else)."),
    json_out: bool = _JSON,
):
    """STL print sets: each distinct part once per material, build plates, the assembled specimen.

    Example:  granular export stl specimen.json -o print/
    """
    from ..errors import InputError
    from ..fabrication.stl import check_print_chord_error, print_set

    check_finite("--chord-error", chord_error, positive=True, valid="a length in mm, e.g. 0.016")
    check_finite("--spacing", spacing, valid="a gap in mm ≥ 0")
    if spacing < 0:
        raise InputError(f"--spacing = {spacing:g} mm; valid: a gap between parts on a plate ≥ 0 mm (default 3)")
    _refuse_a_file(output)                       # before any work: -o print.stl names a file, not a folder
    s = _load(specimen_file)
    check_print_chord_error(s, chord_error, "--chord-error")        # named by its option, before the work
    ps = print_set(s, chord_error, _parse_tray(tray), spacing)
    names = ps.file_names() + ["manifest.json"]
    summary = {"specimen": str(specimen_file), **ps.summary(), "files": names}
    _write_stl_folder(output, ps, summary, force)
    if json_out:
        return print_json(summary)
    c = console()
    for m, n in ps.segments.items():
        c.print(f"{m}: {n} segments per circle (chord error ≤ {chord_error * 1000:g} µm)")
    for sh in summary["shapes"]:
        c.print(f"  {sh['file']}: {sh['count']} × ({sh['volume_mm3']:.2f} mm³)")
    c.print(f"{len(ps.plates)} build plate(s); wrote {len(names)} files to {output}")


@export_app.command("dxf")
def dxf(
    specimen_file: Path = _SPEC, output: Path = _OUT,
    wall: float = typer.Option(15.0, "--wall", help="Fixture wall thickness, mm."),
    bolts: bool = typer.Option(True, "--bolts/--no-bolts", help="Bolt holes in the wall."),
    bolt_diameter: float = typer.Option(5.5, "--bolt-diameter", help="Bolt-hole diameter, mm (M5 clearance)."),
    ids: bool = typer.Option(True, "--ids/--no-ids", help="Write part ids into the drawing."),
    force: bool = _FORCE, json_out: bool = _JSON,
):
    """DXF fixture drawing (mm): cavity, outer plate, bolt holes, particle outlines by layer, ids, title block.

    Example:  granular export dxf specimen.json -o fixture/
    """
    from ..errors import InputError
    from ..fabrication.dxf import dxf_text

    check_finite("--wall", wall, positive=True, valid=f"a thickness in mm, up to {MAX_WALL_MM:g}")
    if wall > MAX_WALL_MM:        # its bolt holes, every 60 mm round the plate: 1e9 mm hung the export
        raise InputError(f"--wall = {wall:g} mm; valid: a thickness in mm, up to {MAX_WALL_MM:g}")
    check_finite("--bolt-diameter", bolt_diameter, positive=True, valid="a diameter in mm")
    s = _load(specimen_file)
    target = _check_all(output, ["fixture.dxf"], force)[0]
    text = dxf_text(s, wall_mm=wall, bolt_holes=bolts, bolt_diameter_mm=bolt_diameter, ids=ids)
    _write_all(output, {"fixture.dxf": text.encode("utf-8")}, force)
    out = {"file": str(target), "width_mm": s.width_mm, "height_mm": s.height_mm, "wall_mm": wall,
           "parts": len(s.parts)}
    if json_out:
        return print_json(out)
    console().print(f"wrote {target} ({s.width_mm:.3f} × {s.height_mm:.3f} mm cavity, wall {wall:g} mm)")


@export_app.command("preview")
def preview(
    specimen_file: Path = _SPEC, output: Path = _OUT,
    dpi: int = typer.Option(150, "--dpi", help="PNG resolution."),
    force: bool = _FORCE, json_out: bool = _JSON,
):
    """SVG and PNG preview of the specimen (hard and soft coloured, trimmed pieces outlined).

    Example:  granular export preview specimen.json -o preview/
    """
    from ..errors import InputError
    from ..fabrication.preview import to_png, to_svg

    if dpi < 10 or dpi > 2400:
        raise InputError(f"--dpi = {dpi} is outside 10–2400")
    s = _load(specimen_file)
    svg_path, png_path = _check_all(output, ["specimen.svg", "specimen.png"], force)
    svg, png = to_svg(s), to_png(s, dpi)
    _write_all(output, {"specimen.svg": svg, "specimen.png": png}, force)
    out = {"files": [str(svg_path), str(png_path)]}
    if json_out:
        return print_json(out)
    console().print(f"wrote {svg_path} and {png_path}")


def register(app: typer.Typer) -> None:
    app.add_typer(export_app, name="export")
