"""The energy pieces of a fixture scene: meshed soft pieces, rigid hard discs, walls.

Like ``simulate.build_system`` for a unit cell, with ``FixtureSpace`` in place of the
periodic cell and the ``Walls`` piece added.  Full soft discs use the ring mesh scaled
to their radius; trimmed pieces (halves, segments, polygons) the same mesh mapped onto
the piece (``piece_mesh``), so every soft body has the same topology.  Contact
stiffness and smoothing width follow the unit cell's rules (``SceneResolution``), with
h the boundary node spacing of a full disc.
"""

from __future__ import annotations

import numpy as np

from ..documents import Scene
from ..errors import InputError
from ..fabrication.trimming import disc_box_area, overhangs, piece_outline
from ..tolerances import SLIVER_MM
from .effects import has_friction, soft_shear_modulus
from .friction import Friction
from .elasticity import SoftElasticity
from .fixture_space import FixtureSpace
from .hard_contact import HardHardContact, NodeCircleContact
from .hyperelastic import MooneyRivlinPS
from .imperfections import apply_imperfections
from .layout import Layout
from .mesh import disc_mesh
from .piece_mesh import piece_mesh
from .soft_contact import NodeSegmentContact
from .system import System, step_limit
from .walls import Walls

__all__ = ["build_fixture_system"]


def _bodies(scene: Scene, n_rings: int):
    """(soft bodies: list of (n_mesh, 2) node arrays, mm; hard centres (n, 2); hard radii (n,);
    the unit ring mesh).

    With ``scene.imperfections`` every disc — soft, hard, and the uncut disc of every
    trimmed piece — is scattered like a unit cell's (``apply_imperfections``, one draw
    over all of them), and a trimmed piece is trimmed again from its scattered disc
    (``fabrication.trimming.piece_outline``): its straight edges stay on the walls, as a
    piece printed from a scattered disc would be; one the scatter moved clear of every
    wall becomes a full disc."""
    unit = disc_mesh(1.0, n_rings)
    full = [d for d in scene.discs if d.kind == "L"]
    hard = [d for d in scene.discs if d.kind == "S"]
    c = np.array([(d.x, d.y) for d in full + hard] + [p.centre for p in scene.parts], dtype=float).reshape(-1, 2)
    r = np.array([d.radius for d in full + hard] + [p.radius for p in scene.parts], dtype=float)
    c, r = apply_imperfections(c, r, scene.imperfections)
    n_full, n_hard = len(full), len(hard)
    bodies = [c[k] + r[k] * unit.nodes for k in range(n_full)]
    box = (0.0, 0.0, float(scene.a1[0]), float(scene.a2[1]))
    for k, p in enumerate(scene.parts):
        ck, rk = c[n_full + n_hard + k], float(r[n_full + n_hard + k])
        if not scene.imperfections:
            bodies.append(piece_mesh(p.outline, p.centre, p.radius, n_rings).nodes)
        elif np.all(overhangs(ck[None], np.array([rk]), box) <= SLIVER_MM):
            bodies.append(ck + rk * unit.nodes)                       # scattered clear of the walls
        elif disc_box_area(ck[None], np.array([rk]), box)[0] < 0.05 * np.pi * rk**2:
            raise InputError(f"imperfections {[i.model_dump() for i in scene.imperfections]} leave trimmed part "
                             f"{p.part} with under 5 % of its disc inside the cavity; valid: a scatter small "
                             "against the particles (position ≪ r, radius ≪ 1)")
        else:
            bodies.append(piece_mesh(piece_outline(ck, rk, box), tuple(ck), rk, n_rings).nodes)
    return bodies, c[n_full:n_full + n_hard], r[n_full:n_full + n_hard], unit


def build_fixture_system(scene: Scene) -> tuple[System, np.ndarray]:
    """(System, start positions (n_points, 2) mm) of a ``geometry = "fixture"`` scene."""
    W0, H0 = float(scene.a1[0]), float(scene.a2[1])
    if not (W0 > 0 and H0 > 0 and scene.a1[1] == 0 and scene.a2[0] == 0):
        raise InputError(f"fixture scene a1 = {scene.a1}, a2 = {scene.a2}: valid a1 = (W0, 0), a2 = (0, H0) "
                         "with W0, H0 > 0 (the cavity)")
    res = scene.resolution
    bodies, hard_c, hard_r, unit = _bodies(scene, res.rings)
    if not bodies:
        raise InputError("scene has no soft (L) disc or part; the simulator needs at least one")
    soft_ref = np.vstack(bodies)
    centres = np.array([b[0] for b in bodies])
    bound = np.array([np.linalg.norm(b - b[0], axis=1).max() for b in bodies])
    layout = Layout(unit, centres, bound, hard_c, hard_r, soft_reference=soft_ref, rotations=has_friction(scene))
    space = FixtureSpace(W0, H0)
    m = scene.soft_material
    material = MooneyRivlinPS(m.C10_MPa, m.C01_MPa or 0.0, m.D1_per_MPa)
    G0 = soft_shear_modulus(m)
    radii = [d.radius for d in scene.discs if d.kind == "L"] + [p.radius for p in scene.parts]
    R = float(np.mean(radii))
    h = 2.0 * np.pi * R / len(unit.boundary)
    k_node = np.full(len(unit.boundary), res.penalty * G0)
    margin = 0.25 * R
    w_soft, w_hard = res.smoothing * h / res.penalty, res.smoothing * h / res.penalty_hard
    contact = [NodeCircleContact(layout, space, k_node, margin, w_soft),
               HardHardContact(layout, space, res.penalty_hard * G0, margin, w_hard),
               NodeSegmentContact(layout, space, k_node, margin, depth=0.25 * R, width=w_soft)]
    walls = Walls(layout, space, res.penalty * G0, res.penalty_hard * G0, w_soft)
    pieces = [SoftElasticity(layout, material), *contact, walls]
    if has_friction(scene):
        pieces.append(Friction(space, [(c, scene.mu_particle) for c in contact] + [(walls, scene.mu_wall)],
                               eps=h / res.penalty))
    system = System(layout, space, pieces, auto_refresh=True)   # bodies may travel > margin per increment
    x = layout.reference_points()
    if scene.perturbation_mm > 0:
        rng = np.random.default_rng(scene.seed)
        x[: layout.n_soft_nodes] += np.repeat(rng.standard_normal((layout.n_soft, 2)) * scene.perturbation_mm,
                                              layout.n_mesh, axis=0)
        x[layout.hard_points()] += rng.standard_normal((layout.n_hard, 2)) * scene.perturbation_mm
    system.force_scale = G0 * h
    system.max_step = step_limit(layout, h)
    return system, x


def fixture_pattern_matcher(scene: Scene, layout: Layout, space: FixtureSpace, initial: str, final: str,
                            chi: float):
    """(x (n_points, 2), F̄) -> pattern match s of the specimen's interior (``finite_pattern_match``).

    Interior hard discs: centre at least 2R + r from every current wall (R, r the largest
    soft and hard radii), so that their three nearest hard and soft neighbours are whole
    discs of the pattern, not pieces cut by a wall; the soft neighbours are the full
    discs' centres (the trimmed pieces are left out).  ε = F̄₂₂ − 1 is applied along the
    design's θ (``source.theta_deg``) to the squeezed reference, in the design's frame.
    """
    from ..geometry.loading import applied_gradient
    from .pattern_match import finite_pattern_match

    n_full = sum(1 for d in scene.discs if d.kind == "L")
    R = max([d.radius for d in scene.discs if d.kind == "L"] + [p.radius for p in scene.parts])
    r = float(layout.hard_radii.max()) if layout.n_hard else 0.0
    reach = 2.0 * R + r
    theta = float(scene.source.get("theta_deg", 90.0))
    full_centres = layout.centre_nodes()[:n_full]
    hard = layout.hard_points()

    def match(x: np.ndarray, F: np.ndarray) -> float:
        c = x[hard]
        top = space.plate(F)
        interior = ((c[:, 0] >= reach) & (c[:, 0] <= space.width - reach)
                    & (c[:, 1] >= reach) & (c[:, 1] <= top - reach))
        return finite_pattern_match(x[full_centres], c, interior, applied_gradient(theta, F[1, 1] - 1.0),
                                    initial, final, chi, R)

    return match
