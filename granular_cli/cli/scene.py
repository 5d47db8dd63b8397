"""``granular scene DESIGN|SPECIMEN -o scene.json``: the built-in simulator's input.

A design gives a periodic unit-cell scene; a specimen (``granular specimen``) gives the
fixture scene of the full specimen in its walls."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..documents import MAX_RADIUS_SCATTER, MAX_SCATTER_FRACTION
from .common import check_finite, check_suffix, console, parse_cells, print_json

__all__ = ["register", "MAX_RADIUS_SCATTER"]



def scene(
    design_file: Path = typer.Argument(..., help="A design (granular design -o design.json) for a unit cell, or a "
                                                 "specimen (granular specimen -o specimen.json) for the fixture."),
    output: Path = typer.Option(..., "--output", "-o", help="Scene file to write (JSON)."),
    db: Optional[str] = typer.Option(None, "--db", help="Materials database file the scene copies its materials "
                                     "from (an existing one; default: $GRANULAR_DB or the user data dir)."),
    cells: str = typer.Option("1x1", "--cells", help="Periodic cell of M1xM2 primitive cells."),
    strain: float = typer.Option(None, "--strain", help="Target engineering strain along θ (default: the design's)."),
    unload: bool = typer.Option(False, "--unload", help="Return to ε = 0 after the target (reversibility)."),
    d_strain: float = typer.Option(None, "--d-strain", help="Largest strain increment (default 0.01 for a "
                                                            "frictionless 1x1 unit cell, 0.005 with friction or "
                                                            "more cells, 0.02 for a fixture)."),
    rings: int = typer.Option(None, "--rings", help="Mesh rings per soft disc (6·rings boundary nodes; "
                                                    "default 8 for a unit cell, 4 for a fixture)."),
    mu: float = typer.Option(0.0, "--mu", help="Particle–particle friction μ (the paper's FE used 0.1)."),
    mu_wall: float = typer.Option(None, "--mu-wall", help="Particle–wall friction of a fixture scene "
                                                          "(default: --mu)."),
    radius_scatter: float = typer.Option(0.0, "--radius-scatter", help="Imperfections: std of r/r0 − 1 of every "
                                         f"disc (0 ≤ s ≤ {MAX_RADIUS_SCATTER:g}; e.g. 0.01 for 1 %)."),
    position_scatter: float = typer.Option(0.0, "--position-scatter", help="Imperfections: std of each centre "
                                           "coordinate, mm (0 ≤ s ≤ a quarter of the smallest radius)."),
    friction_passes: Optional[int] = typer.Option(None, "--friction-passes", help="With friction: re-solve each "
                                                  "increment N times (0–5) with its friction lagged from its own end, "
                                                  "not its start (closer to CalculiX on the specimen, 1.2–1.5× the time "
                                                  "for one pass; default 0, 1 with --fine and friction; docs/sim.md)."),
    contact_samples: int = typer.Option(0, "--contact-samples", help="Points per soft boundary segment, on the arc "
                                        "through its nodes, that also press on rigid hard discs (0–4; 0: the nodes "
                                        "only, and a hard disc can sink between two; docs/sim.md)."),
    hold: float = typer.Option(None, "--hold", help="Holding step: every part's centre held at its affine position "
                               "to this |ε|, then released, as the CalculiX decks do (default 0.01 for a fixture, "
                               "the specimen deck's; 0 for a unit cell; 0 = none)."),
    fine: bool = typer.Option(False, "--fine", help="A fixture at the fine level: 5 rings, Δε = 0.01 and, with "
                              "friction, one friction pass (within 10 % of CalculiX on every seed measured of the "
                              "paper's specimen with μ = 0.1, about 1.7x the defaults' time; --rings / --d-strain / "
                              "--friction-passes still override; docs/sim.md)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the symmetry-breaking jitter and of the imperfections."),
    hard_particles: str = typer.Option("auto", "--hard-particles", help="auto: hard discs rigid when E_hard/E0_soft "
                                       "≥ 100, else meshed and elastic; deformable: always meshed (to check the rigid "
                                       "assumption)."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing output."),
    json_out: bool = typer.Option(False, "--json", help="Print the scene as JSON as well."),
):
    """Build a periodic unit-cell scene from a design, or a fixture scene from a specimen
    (materials copied from the database).  --mu is the particle friction, --mu-wall the
    fixture's wall friction (default: the same μ); μ > 0 brings in the friction effect.

    --radius-scatter and --position-scatter add seeded imperfections (Monte-Carlo
    robustness: vary --seed); in a fixture the trimmed pieces are trimmed again from their
    scattered discs.  Hard discs are rigid unless their material is less than 100x stiffer
    than the soft one, or --hard-particles deformable asks for them meshed and elastic.

    Example:  granular scene design.json --cells 1x1 --strain -0.3 -o scene.json
              granular scene specimen.json --strain -0.2 -o fixture.json
              granular scene specimen.json --radius-scatter 0.01 --seed 3 -o fixture-3.json
              granular scene specimen.json --mu 0.1 --fine -o fixture-fine.json
    """
    from ..documents import MAX_CONTACT_SAMPLES, MAX_FRICTION_PASSES, MIN_STRAIN, SceneResolution, load_document
    from ..errors import InputError
    from ..files import check_writable, write_text
    from ..materials import read_db, soft_and_hard
    from ..sim import FIXTURE_MAX_ITERATIONS, FIXTURE_RINGS, scene_from_design, scene_from_specimen
    from ..sim.specimen_scene import FIXTURE_FINE_D_STRAIN, FIXTURE_FINE_FRICTION_PASSES, FIXTURE_FINE_RINGS
    from ..sim.accuracy import level_label
    from ..sim.effects import derive_effects
    from ..sim.scene import check_friction, check_hard_particles, check_hold

    check_suffix("--output", output, (".json",), "a scene document")
    check_writable(output, force=force)
    check_hard_particles(hard_particles, "--hard-particles")
    m1, m2 = parse_cells(cells)
    if strain is not None:
        check_finite("--strain", strain, valid=f"{MIN_STRAIN:g} ≤ ε < 0")
    step = {}                         # --d-strain, or each scene builder's own default for its kind
    if d_strain is not None:
        check_finite("--d-strain", d_strain, positive=True, valid="0 < Δε ≤ 0.1")
        if d_strain > 0.1:
            raise InputError(f"--d-strain = {d_strain:g} is too large; valid: 0 < Δε ≤ 0.1")
        step["d_strain"] = d_strain
    if rings is not None and not 2 <= rings <= 40:
        raise InputError(f"--rings = {rings} is outside 2–40")
    for name, v in (("--mu", mu), ("--mu-wall", mu_wall)):
        if v is not None:
            check_friction(v, name)
    if friction_passes is None:       # the fine level's pass, where there is friction to re-solve
        friction_passes = FIXTURE_FINE_FRICTION_PASSES if fine and (mu or mu_wall) else 0
    if not 0 <= friction_passes <= MAX_FRICTION_PASSES:
        raise InputError(f"--friction-passes = {friction_passes} is outside 0–{MAX_FRICTION_PASSES}")
    if friction_passes and not (mu or mu_wall):
        raise InputError(f"--friction-passes = {friction_passes} re-solves the friction, but the scene has none; "
                         "valid: --mu > 0 (the paper: 0.1), or no --friction-passes")
    if not 0 <= contact_samples <= MAX_CONTACT_SAMPLES:
        raise InputError(f"--contact-samples = {contact_samples} is outside 0–{MAX_CONTACT_SAMPLES}")
    doc = load_document(design_file, expect=("design", "specimen"))
    held = {}                         # --hold, or each scene builder's own default for its kind
    if hold is not None:
        target = strain if strain is not None else (doc.design.strain if doc.kind == "specimen" else doc.strain)
        held["hold_strain"] = check_hold(hold, target, "--hold")
    imperfections = _imperfections(doc, radius_scatter, position_scatter, seed)
    if fine and doc.kind != "specimen":
        raise InputError("--fine is the fixture's fine level; valid: a specimen (granular specimen -o specimen.json), "
                         "or --rings / --d-strain for a unit cell")
    if mu_wall is not None and doc.kind != "specimen":
        raise InputError(f"--mu-wall = {mu_wall:g} is the particle–wall friction of a fixture; a unit cell has no "
                         "walls (valid: a specimen, or --mu for the particles' friction)")
    if doc.kind == "specimen":
        if cells != "1x1":
            raise InputError(f"--cells = {cells} applies to unit cells; a specimen scene has the specimen's own "
                             f"{doc.cells[0]}x{doc.cells[1]} periods (valid: leave --cells out)")
        if fine:
            rings = rings or FIXTURE_FINE_RINGS
            step.setdefault("d_strain", FIXTURE_FINE_D_STRAIN)
        res = SceneResolution(rings=rings or FIXTURE_RINGS, max_iterations=FIXTURE_MAX_ITERATIONS,
                              friction_passes=friction_passes, contact_samples=contact_samples)
        sc = scene_from_specimen(doc, *soft_and_hard(doc.soft_material, doc.hard_material, read_db(db)),
                                 strain=strain, unload=unload, **step, mu=mu,
                                 mu_wall=mu if mu_wall is None else mu_wall, resolution=res,
                                 imperfections=imperfections, seed=seed, hard_particles=hard_particles, **held)
        derive_effects(sc)                # a scene the simulator would refuse is refused here, before writing
        write_text(output, sc.to_json(), force=force)
        if json_out:
            return print_json(sc.model_dump(mode="json"))
        held_to = f", held to ε = {-sc.loading.hold_strain:g}" if sc.loading.hold_strain else ""
        console().print(f"scene: fixture {doc.width_mm:.2f} x {doc.height_mm:.2f} mm, {len(sc.discs)} discs + "
                        f"{len(sc.parts)} trimmed pieces, ε → {_path_text(sc.loading.path)} (plate along y{held_to}), "
                        f"{level_label(sc.resolution.rings, sc.loading.d_strain, sc.resolution.friction_passes)} -> {output}")
        return None
    design = doc
    from ..fabrication.layout import check_unit_cell_size

    check_unit_cell_size(m1, m2, len(design.initial_cell.discs))       # before the scene is built
    rings = rings or 8
    sc = scene_from_design(design, *soft_and_hard(design.soft_material, design.hard_material, read_db(db)),
                           cells=(m1, m2), strain=strain, unload=unload, **step, mu=mu,
                           resolution=SceneResolution(rings=rings, friction_passes=friction_passes,
                                                      contact_samples=contact_samples),
                           imperfections=imperfections, seed=seed,
                           hard_particles=hard_particles, **held)
    derive_effects(sc)
    write_text(output, sc.to_json(), force=force)
    if json_out:
        return print_json(sc.model_dump(mode="json"))
    console().print(f"scene: {design.pair} χ = {design.chi:g}, {m1}x{m2} cells, {len(sc.discs)} discs, "
                    f"ε → {_path_text(sc.loading.path)}, θ = {sc.loading.theta_deg:g}° -> {output}")


def _path_text(path) -> str:
    """The strain path's waypoints as the user gave them: "-0.2", "-0.3 → 0"."""
    return " → ".join(f"{e:g}" for e in path)


def _imperfections(doc, radius_scatter: float, position_scatter: float, seed: int):
    """The scene's SceneImperfections from the scatter options, checked against the document's
    particles: a larger scatter than this makes overlaps deeper than the contact model's
    working penetration, not an imperfection."""
    from ..documents import SceneImperfection
    from ..errors import InputError

    if seed < 0:
        raise InputError(f"--seed = {seed}; valid: an integer ≥ 0")
    check_finite("--radius-scatter", radius_scatter, valid=f"0 ≤ s ≤ {MAX_RADIUS_SCATTER:g}")
    check_finite("--position-scatter", position_scatter, valid="0 ≤ s mm")
    if not 0.0 <= radius_scatter <= MAX_RADIUS_SCATTER:
        raise InputError(f"--radius-scatter = {radius_scatter:g}; valid: 0 ≤ s ≤ {MAX_RADIUS_SCATTER:g}")
    radii = [p.radius for p in doc.parts] if doc.kind == "specimen" else [doc.radius_mm, doc.small_radius_mm]
    limit = MAX_SCATTER_FRACTION * min(radii)
    if not 0.0 <= position_scatter <= limit:
        raise InputError(f"--position-scatter = {position_scatter:g} mm; valid: 0 ≤ s ≤ {limit:.3g} mm "
                         "(a quarter of the smallest radius)")
    out = []
    if radius_scatter > 0:
        out.append(SceneImperfection(kind="radius", scatter=radius_scatter, seed=seed))
    if position_scatter > 0:
        out.append(SceneImperfection(kind="position", scatter=position_scatter, seed=seed))
    return tuple(out)


def register(app: typer.Typer) -> None:
    app.command("scene")(scene)
