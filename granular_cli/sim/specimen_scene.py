"""From a Specimen to a fixture Scene: every part in its cavity, walls around it.

Frame of the specimen (``documents.Specimen``): the cavity is [0, W0] × [0, H0], y the
loading direction, so the scene's θ is 90° (F̄ = diag(1, 1 + ε) places the plate); the
design's θ is kept in ``source``.  Full soft discs and the hard discs go in ``discs``,
halves, segments and polygons (soft discs cut by the walls) in ``parts`` with their
exact outlines.  Dropped pieces (hard discs crossing a wall, slivers below the printing
minimum) are not printed, so they are not simulated either.
"""

from __future__ import annotations

import math

from ..documents import DiscDoc, Scene, SceneLoading, ScenePart, SceneResolution, Specimen
from ..errors import InputError
from .scene import check_friction, check_hard_particles, check_hold, scene_material

__all__ = ["scene_from_specimen", "FIXTURE_RINGS", "FIXTURE_MAX_ITERATIONS", "FIXTURE_D_STRAIN", "FIXTURE_HOLD_STRAIN",
           "FIXTURE_FINE_RINGS", "FIXTURE_FINE_D_STRAIN", "FIXTURE_FINE_FRICTION_PASSES"]

#: Newton iterations per increment in a fixture scene: the finite specimen has floppy
#: (mechanism) modes at small strain — its discs slide at the walls and roll on each other —
#: and its increments there cost 30–400 iterations (docs/sim.md).
FIXTURE_MAX_ITERATIONS = 200

#: default mesh rings of a fixture scene's soft pieces: 4 (24 boundary nodes, 5754 dof for the
#: paper's specimen with friction).  Measured against CalculiX's finest specimen mesh (1.25 mm, μ = 0.1,
#: to ε = −0.2, Δε = 0.02; docs/sim-history.md, "Seventh session"): 4 rings 10.6–11.6 % RMS of σ_eng in
#: 8.4–10.2 s over three seeds, 6 rings 18–26 % in 46–48 s, 3 rings 26 % in 4–6 s.  6 rings load
#: earlier at small strain (the floppy start is the coarse mesh's) but overshoot after the pairing;
#: ``--rings`` chooses.
FIXTURE_RINGS = 4

#: default strain increment of a fixture scene: 0.02.  A fixture increment costs 30–90 Newton
#: iterations almost whatever its size (the contacts' and the slips' switching, not the size
#: of the step, sets the count), so halving their number nearly halves the run; against
#: CalculiX's finest specimen mesh (4 rings, μ = 0.1, to −0.2, seeds 0/1/2; docs/sim.md,
#: "Seventh session") Δε = 0.02 is 10.6–11.6 % RMS of σ_eng against 11.1–11.2 % at 0.01, and
#: 0.025 or 0.04 are 12–17 % (a contact closing within an increment gets its friction only
#: from the next one).  ``--d-strain`` chooses.
FIXTURE_D_STRAIN = 0.02

#: the fine fixture level (``granular scene SPECIMEN --fine``): 5 rings at Δε = 0.01 with one
#: friction pass (each increment solved again with its friction lagged from its own end;
#: with friction only — a frictionless fine scene has no pass), with the decks' hold.  Measured
#: against CalculiX's finest specimen mesh (1.25 mm, μ = 0.1, to −0.2, seeds 0–7; docs/sim.md,
#: "Which level to pick", eighteenth session): 8.1–8.6 % RMS of σ_eng (median 8.3 %, every seed
#: under 10 %) in 9.0–10.1 s (6.2–7.5 s in the nineteenth session, the same code), where the defaults
#: (4 rings, Δε = 0.02) give 11.3–13.2 % on six seeds and 17.7 / 20.5 % on two (median 12.1 %) in
#: 5.8 s (seed 0; 4.2–4.6 s in the nineteenth).  Until the seventeenth session the fine level was 6
#: rings at Δε = 0.005 without a pass: 5.8–11.6 % (median 8.3 %, six seeds of eight under 10 %)
#: in 14–22 s.
FIXTURE_FINE_RINGS = 5
FIXTURE_FINE_D_STRAIN = 0.01
FIXTURE_FINE_FRICTION_PASSES = 1

#: default holding step of a fixture scene (effect ``hold``, ``SceneLoading.hold_strain``): the
#: full-specimen deck's, ``decks.full_specimen.FULL_HOLD_STRAIN`` (a test holds the two equal), so
#: a scene and the deck made from the same specimen load alike.
FIXTURE_HOLD_STRAIN = 0.01


def scene_from_specimen(specimen: Specimen, soft, hard, *, strain: float | None = None, unload: bool = False,
                        d_strain: float = FIXTURE_D_STRAIN, mu: float = 0.0, mu_wall: float | None = None,
                        resolution: SceneResolution | None = None, imperfections=(), seed: int = 0,
                        hard_particles: str = "auto", hold_strain: float | None = None) -> Scene:
    """The fixture scene of ``specimen`` (``fabrication.make_specimen``).

    ``soft``, ``hard`` : material models (``granular_cli.materials``).
    ``strain`` : target ε_eng = plate displacement / H0 (default: the design's strain).
    ``mu``, ``mu_wall`` : particle–particle and particle–wall friction (the paper's table: 0.1 each);
    ``mu_wall`` defaults to ``mu``, as ``granular scene --mu-wall`` does (until the eighth session
    it defaulted to 0 here: frictionless walls unless asked).
    ``resolution`` : default ``SceneResolution(rings=FIXTURE_RINGS, max_iterations=FIXTURE_MAX_ITERATIONS)``.
    ``imperfections`` : ``SceneImperfection``s (radius or position scatter); trimmed pieces are
    trimmed again from their scattered discs (``fixture``).
    ``hard_particles`` : "auto" (rigid when E_hard/E0_soft ≥ 100, else meshed) or "deformable".
    ``hold_strain`` : every part's centre held at its affine position to |ε| = hold_strain, as
    the full-specimen deck does; default ``FIXTURE_HOLD_STRAIN``, or none for a target strain no
    further than it (the deck then holds to the target: nothing would be left to release); 0: no hold.
    """
    mu_wall = mu if mu_wall is None else mu_wall
    target = specimen.design.strain if strain is None else strain
    if not math.isfinite(target) or not -0.6 <= target < 0:
        raise InputError(f"strain = {target:g} must be compressive, in [-0.6, 0)")
    for name, value in (("mu", mu), ("mu_wall", mu_wall)):
        check_friction(value, name)
    if hold_strain is None:
        hold_strain = FIXTURE_HOLD_STRAIN if -target > FIXTURE_HOLD_STRAIN else 0.0
    check_hold(hold_strain, target)
    discs, parts = [], []
    for p in specimen.parts:
        if p.kind == "hard" and p.shape != "full":
            raise InputError(f"specimen part {p.id} is a trimmed hard piece ({p.shape}); hard discs are never "
                             "trimmed — valid: hard parts of shape 'full'")
        if p.shape == "full":
            discs.append(DiscDoc(kind="L" if p.kind == "soft" else "S", x=p.centre[0], y=p.centre[1],
                                 radius=p.radius))
        else:
            parts.append(ScenePart(part=p.id, shape=p.shape, centre=p.centre, radius=p.radius,
                                   outline=p.outline))
    if not any(d.kind == "L" for d in discs) and not parts:
        raise InputError("specimen has no soft part; the simulator needs at least one")
    d = specimen.design
    path = (target, 0.0) if unload else (target,)
    scene = Scene(
        geometry="fixture",
        source={"pair": d.pair, "chi": d.chi, "pattern": specimen.pattern, "theta_deg": d.theta_deg,
                "specimen_cells": f"{specimen.cells[0]}x{specimen.cells[1]}"},
        cells=specimen.cells, a1=(specimen.width_mm, 0.0), a2=(0.0, specimen.height_mm),
        discs=tuple(discs), parts=tuple(parts), thickness_mm=specimen.thickness_mm,
        soft_material=scene_material(soft), hard_material=scene_material(hard),
        mu_particle=mu, mu_wall=mu_wall,
        loading=SceneLoading(theta_deg=90.0, path=path, d_strain=d_strain, hold_strain=hold_strain),
        resolution=resolution or SceneResolution(rings=FIXTURE_RINGS, max_iterations=FIXTURE_MAX_ITERATIONS),
        imperfections=tuple(imperfections), seed=seed, hard_particles=check_hard_particles(hard_particles),
    )
    if scene.imperfections:                      # a scatter no fixture can hold fails here, not at the run
        from .fixture import scattered_bodies

        scattered_bodies(scene, scene.resolution.rings)
    return scene
