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
from .effects import hard_is_deformable, has_friction, soft_shear_modulus
from .contacts import contact_pieces
from .elasticity import elastic_pieces
from .friction import Friction
from .fixture_space import FixtureSpace
from .imperfections import apply_imperfections
from .layout import Layout
from .mesh import disc_mesh
from .piece_mesh import piece_mesh
from .system import System, step_limit
from .walls import Walls

__all__ = ["build_fixture_system", "scattered_bodies", "TRIM_FRACTION"]


#: a scattered soft disc that crosses a wall by more than this fraction of the boundary node
#: spacing h is trimmed there; by less, it is kept whole and moved in to touch the wall (a cut
#: that shallow would leave a sliver edge in the mesh)
TRIM_FRACTION = 0.05


def scattered_bodies(scene: Scene, n_rings: int):
    """The scene's soft bodies and hard discs after its imperfections, before meshing:
    (soft: list of (centre (2,), radius, outline or None — None for a whole disc), hard
    centres (n, 2), hard radii (n,)), soft in the scene's order (full discs, then parts).

    With ``scene.imperfections`` every disc — soft, hard, and the uncut disc of every
    trimmed piece — is scattered as a unit cell's (``apply_imperfections``: one draw over
    all of them, full soft discs first, then hard discs, then the pieces).  A soft disc the
    scatter carries across a wall by more than ``TRIM_FRACTION`` of the node spacing is
    trimmed there (``fabrication.trimming.piece_outline``: straight edges on the walls, as a
    part printed from the scattered disc and laid in the fixture would be) — a trimmed piece
    is trimmed again from its scattered disc, a full disc pushed into a wall becomes a piece;
    off a wall it crosses by less it is first moved in to touch it (so no cut is a sliver), and
    one that then crosses no wall is a whole disc.
    Hard discs are never trimmed: one carried across a wall is moved in to touch it.  A
    piece left with under 5 % of its disc in the cavity is an ``InputError``."""
    full = [d for d in scene.discs if d.kind == "L"]
    hard = [d for d in scene.discs if d.kind == "S"]
    if not scene.imperfections:
        soft = [(np.array([d.x, d.y]), d.radius, None) for d in full]
        soft += [(np.asarray(p.centre, dtype=float), p.radius, p.outline) for p in scene.parts]
        return (soft, np.array([(d.x, d.y) for d in hard], dtype=float).reshape(-1, 2),
                np.array([d.radius for d in hard], dtype=float))
    c = np.array([(d.x, d.y) for d in full + hard] + [p.centre for p in scene.parts], dtype=float).reshape(-1, 2)
    r = np.array([d.radius for d in full + hard] + [p.radius for p in scene.parts], dtype=float)
    c, r = apply_imperfections(c, r, scene.imperfections)
    box = (0.0, 0.0, float(scene.a1[0]), float(scene.a2[1]))
    h = _mean_soft_radius(scene) * 2.0 * np.pi / (6 * n_rings) if full or scene.parts else 1.0
    n_full, n_hard = len(full), len(hard)
    soft_idx = list(range(n_full)) + list(range(n_full + n_hard, len(r)))
    soft = []
    for k, idx in enumerate(soft_idx):
        ck, rk = c[idx], float(r[idx])
        over = overhangs(ck[None], np.array([rk]), box)[0]
        shallow = over <= TRIM_FRACTION * h
        ck = _moved_in(ck, np.where(shallow, over, 0.0))         # off the walls it barely crosses
        if shallow.all():
            soft.append((ck, rk, None))
            continue
        if disc_box_area(ck[None], np.array([rk]), box)[0] < 0.05 * np.pi * rk**2:
            name = f"trimmed part {scene.parts[k - n_full].part}" if k >= n_full else f"soft disc {k}"
            raise InputError(f"imperfections {[i.model_dump() for i in scene.imperfections]} leave {name} with "
                             "under 5 % of its disc inside the cavity; valid: a scatter small against the "
                             "particles (position ≪ r, radius ≪ 1)")
        soft.append((ck, rk, tuple(piece_outline(ck, rk, box))))
    hard_c, hard_r = c[n_full:n_full + n_hard], r[n_full:n_full + n_hard]
    return soft, _moved_in(hard_c, overhangs(hard_c, hard_r, box)), hard_r.copy()


def _moved_in(centres: np.ndarray, over: np.ndarray) -> np.ndarray:
    """Centres (…, 2) moved by their positive overhangs (…, 4: x0, x1, y0, y1) back inside the walls."""
    o = np.maximum(over, 0.0)
    return centres + np.stack([o[..., 0] - o[..., 1], o[..., 2] - o[..., 3]], axis=-1)


def _mean_soft_radius(scene: Scene) -> float:
    """R (mm): the mean radius of the soft discs and the trimmed pieces' discs, which sets the
    boundary node spacing h = 2πR / (6·rings) of every soft body (a scene of meshed hard discs
    alone: theirs)."""
    radii = [d.radius for d in scene.discs if d.kind == "L"] + [p.radius for p in scene.parts]
    return float(np.mean(radii or [d.radius for d in scene.discs]))


def _bodies(scene: Scene, n_rings: int):
    """(soft bodies: list of (n_mesh, 2) node arrays, mm; hard centres (n, 2); hard radii (n,);
    the unit ring mesh) — ``scattered_bodies`` meshed: whole discs with the ring mesh, trimmed
    pieces with ``piece_mesh``."""
    unit = disc_mesh(1.0, n_rings)
    soft, hard_c, hard_r = scattered_bodies(scene, n_rings)
    bodies = [c + r * unit.nodes if outline is None else piece_mesh(outline, tuple(c), r, n_rings).nodes
              for c, r, outline in soft]
    return bodies, hard_c, hard_r, unit


def build_fixture_system(scene: Scene) -> tuple[System, np.ndarray]:
    """(System, start positions (n_points, 2) mm) of a ``geometry = "fixture"`` scene."""
    W0, H0 = float(scene.a1[0]), float(scene.a2[1])
    if not (W0 > 0 and H0 > 0 and scene.a1[1] == 0 and scene.a2[0] == 0):
        raise InputError(f"fixture scene a1 = {scene.a1}, a2 = {scene.a2}: valid a1 = (W0, 0), a2 = (0, H0) "
                         "with W0, H0 > 0 (the cavity)")
    res = scene.resolution
    bodies, hard_c, hard_r, unit = _bodies(scene, res.rings)
    n_meshed_hard = 0
    if hard_is_deformable(scene):                      # the hard discs meshed, after the soft bodies
        bodies = bodies + [c + r * unit.nodes for c, r in zip(hard_c, hard_r)]
        n_meshed_hard, hard_c, hard_r = len(hard_r), np.zeros((0, 2)), np.zeros(0)
    if not bodies:
        raise InputError("scene has no soft (L) disc or part; the simulator needs at least one meshed body")
    soft_ref = np.vstack(bodies)
    centres = np.array([b[0] for b in bodies])
    bound = np.array([np.linalg.norm(b - b[0], axis=1).max() for b in bodies])
    layout = Layout(unit, centres, bound, hard_c, hard_r, soft_reference=soft_ref,
                    rotations=has_friction(scene) and not n_meshed_hard, hard_bodies=n_meshed_hard)
    space = FixtureSpace(W0, H0)
    G0 = soft_shear_modulus(scene.soft_material)
    R = _mean_soft_radius(scene)
    h = 2.0 * np.pi * R / len(unit.boundary)
    contact, k_nodes = contact_pieces(scene, layout, space, R)
    walls = Walls(layout, space, k_nodes, res.penalty_hard * G0, res.smoothing * h / res.penalty)
    pieces = [*elastic_pieces(scene, layout), *contact, walls]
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
    R = max([d.radius for d in scene.discs if d.kind == "L"] + [p.radius for p in scene.parts] or [0.0])
    r = float(layout.hard_disc_radii.max()) if layout.n_hard_discs else 0.0
    reach = 2.0 * R + r
    theta = float(scene.source.get("theta_deg", 90.0))
    full_centres = layout.centre_nodes()[:n_full]
    hard = layout.hard_disc_points()

    def match(x: np.ndarray, F: np.ndarray) -> float:
        c = x[hard]
        top = space.plate(F)
        interior = ((c[:, 0] >= reach) & (c[:, 0] <= space.width - reach)
                    & (c[:, 1] >= reach) & (c[:, 1] <= top - reach))
        return finite_pattern_match(x[full_centres], c, interior, applied_gradient(theta, F[1, 1] - 1.0),
                                    initial, final, chi, R)

    return match
