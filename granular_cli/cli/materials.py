"""``granular materials``: list, show, add, remove and export the materials database.

Thin: parse, call ``granular_cli.materials``, print.  Every command takes ``--db PATH``
(else ``$GRANULAR_DB``, else the user data dir).
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..errors import InputError, MaterialError
from .common import PLOT_SUFFIXES, check_suffix, console, print_json

__all__ = ["register", "CURVE_STRAINS"]

sub = typer.Typer(
    name="materials",
    help="The materials database: shipped catalogue (paper, section 3) and your additions.",
    no_args_is_help=True,
)

#: engineering strains of ``show --curve``: 0 to 30 % compression in 1 % steps
CURVE_STRAINS = tuple(-i / 100 for i in range(31))

_DB = typer.Option(None, "--db", help="Database file (default: $GRANULAR_DB, else the user data dir); every "
                   "command but add needs an existing one.")
_JSON = typer.Option(False, "--json", help="Print one JSON document instead of a table.")


def _open(db: Optional[Path], *, reading: bool = False):
    """The database of ``--db`` (else the default one, created on first use).  A command that
    only reads (``reading``; and remove) never creates the file a ``--db`` names: a mistyped
    path is refused."""
    from ..materials import open_db, read_db

    return read_db(db) if reading else open_db(db)


def _fmt(x: Optional[float]) -> str:
    return "—" if x is None else f"{x:.6g}"


@sub.command("list")
def list_(db: Optional[Path] = _DB, json_out: bool = _JSON):
    """List every material with its model and initial moduli.

    Example:  granular materials list --json
    """
    with _open(db, reading=True) as d:
        rows = [dict(m.summary(), shipped=d.is_shipped(m.name)) for m in d.list()]
        path = str(d.path)
    if json_out:
        return print_json({"db": path, "materials": rows})
    from rich.table import Table

    t = Table(title=f"Materials ({path})")
    for col in ("name", "model", "E0 MPa", "ν0", "G0 MPa", "K0 MPa", "origin", "source"):
        t.add_column(col, no_wrap=True)
    for r in rows:
        src = "[bold red]UNSOURCED[/]" if not r["sourced"] else "cited"
        t.add_row(r["name"], r["model"], _fmt(r["E0_MPa"]), f"{r['nu0']:.4f}", _fmt(r["G0_MPa"]), _fmt(r["K0_MPa"]),
                  "shipped" if r["shipped"] else "user", src)
    console().print(t)


@sub.command("show")
def show(
    name: str = typer.Argument(..., help="Material name (case-insensitive), e.g. DM60."),
    curve: bool = typer.Option(False, "--curve", help="Also print the uniaxial plane-stress compression curve to 30 % strain."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Draw that curve to this image file (.png, .pdf, .svg)."),
    force: bool = typer.Option(False, "--force", help="Overwrite the --plot file if it exists."),
    db: Optional[Path] = _DB,
    json_out: bool = _JSON,
):
    """Show one material: parameters, initial moduli, source; optionally its compression curve.

    Examples:  granular materials show DM60 --curve      granular materials show dm60 --json
    """
    from ..files import check_writable

    if plot is not None:              # refuse before any work
        check_suffix("--plot", plot, PLOT_SUFFIXES, "a plot")
        check_writable(plot, force=force)
    with _open(db, reading=True) as d:
        m = d.get(name)
        info = dict(m.summary(), shipped=d.is_shipped(m.name))
    points = None
    if curve or plot is not None:
        from ..materials import uniaxial_plane_stress

        stress = uniaxial_plane_stress(m, list(CURVE_STRAINS))
        points = {"strain": list(CURVE_STRAINS), "nominal_stress_MPa": stress.tolist()}
        if curve:
            info["curve"] = dict(points, state="uniaxial compression, plane stress; engineering strain, nominal stress")
    if plot is not None:
        _plot(m.name, m.model, points, plot, force)
        info["plot"] = str(plot)
    if json_out:
        return print_json(info)
    _print_material(info)


def _print_material(info: dict) -> None:
    from rich.table import Table

    out = console()
    t = Table(title=f"{info['name']} ({info['model']}, {'shipped' if info['shipped'] else 'user'})", show_header=False)
    t.add_column("field")
    t.add_column("value")
    for k, v in info["parameters"].items():
        t.add_row(k, _fmt(v))
    for k in ("G0_MPa", "K0_MPa", "E0_MPa", "nu0", "density_g_cm3"):
        t.add_row(k, _fmt(info[k]))
    t.add_row("source", info["source"] or "[bold red]UNSOURCED[/]")
    if info["notes"]:
        t.add_row("notes", info["notes"])
    out.print(t)
    if "curve" in info:
        c = Table(title="Uniaxial compression, plane stress")
        c.add_column("strain", justify="right")
        c.add_column("nominal stress MPa", justify="right")
        for e, s in zip(info["curve"]["strain"], info["curve"]["nominal_stress_MPa"]):
            c.add_row(f"{e:.2f}", f"{s:.6g}")
        out.print(c)
    if "plot" in info:
        out.print(f"wrote {info['plot']}")


def _plot(name: str, model: str, points: dict, path: Path, force: bool) -> None:
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..files import write_bytes

    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.plot([-e for e in points["strain"]], [-s for s in points["nominal_stress_MPa"]], "o-", ms=3)
    ax.set_xlabel("compressive engineering strain −ε")
    ax.set_ylabel("compressive nominal stress −P11 (MPa)")
    ax.set_title(f"{name} ({model})\nuniaxial compression, plane stress", fontsize=10)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format=path.suffix.lower().lstrip("."))
    plt.close(fig)
    write_bytes(path, buf.getvalue(), force=force)


@sub.command("add")
def add(
    file: Path = typer.Argument(..., help="TOML file: one material (flat fields) or several 'material' array tables."),
    replace: bool = typer.Option(False, "--replace", help="Replace user materials of the same name."),
    db: Optional[Path] = _DB,
    json_out: bool = _JSON,
):
    """Add materials from a TOML file (all or none; identical entries are skipped).

    Example:  granular materials add my-rubber.toml
    """
    from ..materials.catalogue import materials_from_document, parse_toml

    try:
        text = file.read_text("utf-8")
    except OSError as exc:
        raise InputError(f"cannot read {str(file)!r}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise InputError(f"{str(file)!r} is not a UTF-8 text (TOML) file") from None
    doc = parse_toml(text, str(file))
    materials = materials_from_document(doc, str(file))
    with _open(db) as d:
        _check_contacts(doc.get("contact", []), d.contacts(), str(file))
        written = d.add_many(materials, replace=replace)
    unsourced = [m.name for m in materials if not m.sourced and m.name in written]
    if json_out:
        return print_json({"added": written, "skipped": [m.name for m in materials if m.name not in written], "unsourced": unsourced})
    out = console()
    out.print(f"added {', '.join(written)}" if written else "nothing to add (all entries already present)")
    if unsourced:
        out.print(f"[yellow]warning:[/] no source given for {', '.join(unsourced)} (listed as UNSOURCED)")


def _check_contacts(entries, known, where: str) -> None:
    """``[[contact]]`` tables of a file given to ``add`` (an export carries them): each is checked,
    and one the database does not already hold with the same μ is refused — ``add`` adds
    materials, not contact pairs, and must not drop one silently."""
    from pydantic import ValidationError

    from ..materials.contacts import pair_key, parse_contact

    if not isinstance(entries, list):
        raise InputError(f"{where}: 'contact' must be an array of tables ([[contact]])")
    table = {pair_key(c.kind): c.mu for c in known}
    for i, entry in enumerate(entries):
        try:
            pair = parse_contact(entry)
        except (MaterialError, ValidationError) as exc:
            raise InputError(f"{where}, contact {i + 1}: {exc}".splitlines()[0]) from None
        have = table.get(pair_key(pair.kind))
        if have != pair.mu:
            raise InputError(f"{where}, contact {i + 1}: {pair.kind} μ = {pair.mu:g} is not in the contact table "
                             f"({'μ = ' + format(have, 'g') if have is not None else 'no such pair'}); "
                             "'materials add' adds materials only — contact pairs stay as shipped "
                             "(materials/contacts.toml)")


@sub.command("remove")
def remove(name: str = typer.Argument(..., help="A material you added."), db: Optional[Path] = _DB, json_out: bool = _JSON):
    """Remove a material you added (shipped materials cannot be removed).

    Example:  granular materials remove my-rubber
    """
    with _open(db, reading=True) as d:      # a new database would hold nothing to remove
        removed = d.remove(name)
    if json_out:
        return print_json({"removed": removed})
    console().print(f"removed {removed}")


@sub.command("export")
def export(
    output: Optional[Path] = typer.Option(None, "--output", "-o", help="Write to this file instead of stdout."),
    user_only: bool = typer.Option(False, "--user-only", help="Only the materials you added."),
    force: bool = typer.Option(False, "--force", help="Overwrite the output file if it exists."),
    db: Optional[Path] = _DB,
    json_out: bool = typer.Option(False, "--json", help="Export as JSON instead of TOML."),
):
    """Export the database as TOML (material and contact tables), which 'add' reads back.

    Example:  granular materials export -o all-materials.toml
    """
    from ..files import check_writable, write_text
    from ..materials.catalogue import material_to_dict, to_toml

    if output is not None:
        # the file's type says its format: JSON with --json, TOML (which 'add' reads back) without
        check_suffix("--output", output, (".json",) if json_out else (".toml",),
                     "a JSON export (--json)" if json_out else "a TOML export (or --json for .json)")
        check_writable(output, force=force)
    with _open(db, reading=True) as d:
        materials = [m for m in d.list() if not (user_only and d.is_shipped(m.name))]
        contacts = [] if user_only else d.contacts()
        path = d.path
    if json_out:
        import json

        text = json.dumps({"material": [material_to_dict(m) for m in materials],
                           "contact": [c.model_dump(mode="json") for c in contacts]}, indent=2) + "\n"
    else:
        if not materials and not contacts:
            raise MaterialError("nothing to export: the database holds no materials you added")
        text = to_toml(materials, contacts, header=f"granular materials export of {path}")
    if output is None:
        return typer.echo(text, nl=False)
    write_text(output, text, force=force)
    console().print(f"wrote {output} ({len(materials)} materials, {len(contacts)} contact pairs)")


def register(app: typer.Typer) -> None:
    """Attach ``granular materials ...`` to the main app."""
    app.add_typer(sub, name="materials")
