"""``granular groups`` and ``granular packings``: the compact catalogue and perturbed families."""

from __future__ import annotations

from typing import Optional

import typer

from .common import check_ratio, console, print_json

__all__ = ["register"]


def groups(json_out: bool = typer.Option(False, "--json", help="Print JSON instead of a table.")):
    """List the particle-ratio groups (paper §4.1) and their compact packings.

    Example:  granular groups --json
    """
    from ..geometry import GROUPS, FAMILIES
    from ..geometry.pairs import pairs_in_group

    rows = []
    for ratio, members in GROUPS.items():
        fams = [f.name for f in FAMILIES.values() if f.ratio == ratio]
        rows.append({"ratio": ratio, "patterns": list(members), "families": fams,
                     "pairs": [p.name for p in pairs_in_group(ratio)]})
    if json_out:
        return print_json(rows)
    from rich.table import Table

    t = Table(title="Particle-ratio groups (large : small per primitive cell)")
    for col in ("ratio", "compact packings", "constructed families", "transformation pairs"):
        t.add_column(col)
    for r in rows:
        t.add_row(r["ratio"], ", ".join(r["patterns"]), ", ".join(r["families"]) or "—",
                  ", ".join(r["pairs"]) or "—")
    console().print(t)


def packings(
    group: Optional[str] = typer.Option(None, "--group", "-g", help="Only this group, e.g. 1:2."),
    chi: Optional[float] = typer.Option(None, "--chi", help="Show the perturbed families valid at this χ = r/R."),
    json_out: bool = typer.Option(False, "--json", help="Print JSON instead of a table."),
):
    """List Kennedy's nine compact packings, or with --chi the perturbed families at χ.

    Examples:  granular packings --group 1:2      granular packings --chi 0.4 --json
    """
    from ..errors import PatternError
    from ..geometry import COMPACT, GROUPS, families_at
    from ..geometry.families import NOT_DERIVED

    if group is not None and group not in GROUPS:
        raise PatternError(f"unknown group {group!r} (valid: {', '.join(GROUPS)})")
    if chi is None:
        rows = [p.to_dict() for p in COMPACT() if group is None or p.ratio == group]
        for r in rows:
            r.pop("cell", None)
        if json_out:
            return print_json(rows)
        from rich.table import Table

        t = Table(title="Compact packings of two disc sizes (Kennedy 2006)")
        for col in ("pattern", "χ = r/R", "L:S", "density ψ", "structure"):
            t.add_column(col)
        for r in rows:
            dens = f"{r['density']:.6f}" if r["density"] is not None else "—"
            t.add_row(r["pattern"], f"{r['chi']:.10f}", r["ratio"], dens, r["structure"])
        return console().print(t)

    check_ratio(chi)
    found = families_at(chi, group)
    if not found:
        from ..geometry import FAMILIES

        mine = [f for f in FAMILIES.values() if group is None or f.ratio == group]
        if not mine:
            groups = sorted({f.ratio for f in FAMILIES.values()})
            raise PatternError(f"group {group}: no perturbed family of it is constructed (valid groups: "
                               f"{', '.join(groups)}; granular packings --group {group} lists its compact packings)")
        ranges = "; ".join(f"{f.name} {f.chi_range[0]:.6g}–{f.chi_range[1]:g}" for f in mine)
        raise PatternError(f"χ = {chi:g}: no constructed family{' of group ' + group if group else ''} is valid "
                           f"there (valid: {ranges})")
    rows = []
    for fam, br in found:
        cell = fam.cell(chi)
        rows.append({"pattern": fam.name, "ratio": fam.ratio, "branch": br.name,
                     "chi_range": list(fam.chi_range), "branch_range": [br.chi_lo, br.chi_hi],
                     "density": cell.density, "description": br.description,
                     "contacts": len(br.contacts), "cell": cell.to_dict()})
    if json_out:
        return print_json(rows)
    from rich.table import Table

    t = Table(title=f"Perturbed families at χ = {chi:g}")
    for col in ("pattern", "L:S", "branch", "χ range", "density ψ", "contacts/cell", "contact condition"):
        t.add_column(col)
    for r in rows:
        t.add_row(r["pattern"], r["ratio"], r["branch"], f"{r['chi_range'][0]:.4f}–{r['chi_range'][1]:g}",
                  f"{r['density']:.6f}", str(r["contacts"]), r["description"])
    c = console()
    c.print(t)
    if group in (None, "1:1"):
        c.print("not derived yet: " + "; ".join(f"{k} ({v})" for k, v in NOT_DERIVED.items()))


def register(app: typer.Typer) -> None:
    app.command("groups")(groups)
    app.command("packings")(packings)
