"""The contact pieces of a scene (effect ``contact``) and their stiffness, built alike for
periodic cells and fixtures.

Soft boundary nodes against other meshed bodies' boundaries always (``soft_contact``);
against rigid hard circles, and rigid hard discs against each other, when the layout has
rigid hard discs (``hard_contact``).  Stiffness per boundary node ``penalty`` × G0 (hard–hard
``penalty_hard`` × G0); the nodes of meshed hard discs (effect ``deformable-hard``) press
with their own material's scale (``node_stiffness``).
"""

from __future__ import annotations

import numpy as np

from .effects import plane_stress_material, soft_shear_modulus
from .hard_contact import HardHardContact, NodeCircleContact
from .layout import Layout
from .soft_contact import NodeSegmentContact

__all__ = ["contact_pieces", "node_stiffness"]


def node_stiffness(scene, layout: Layout, penalty: float, penalty_hard: float) -> np.ndarray:
    """(n_soft, nb) contact stiffness of every meshed body's boundary nodes: ``penalty`` × the
    shear modulus of the body's material — G0 for the soft discs; a meshed hard disc's own G,
    so that contacts are as stiff against it as against a soft disc relative to its
    stiffness, but at most ``penalty_hard`` × G0, the rigid hard discs' contact stiffness (a
    meshed disc needs no stiffer contact than a rigid one, and VeroWhite's G at 100× would
    be 860× the soft nodes': measured, 3.5× the iterations on the unit cell)."""
    G0 = soft_shear_modulus(scene.soft_material)
    k = np.full(layout.n_soft, penalty * G0)
    if layout.hard_bodies:
        hard = plane_stress_material(scene.hard_material, "hard")
        k[layout.n_soft_bodies:] = min(penalty * 2.0 * (hard.C10 + hard.C01), penalty_hard * G0)
    return np.repeat(k[:, None], len(layout.mesh.boundary), axis=1)


def contact_pieces(scene, layout: Layout, space, R: float):
    """(contact pieces, the soft nodes' stiffness — (nb,) per ring node, or (n_soft, nb) with
    meshed hard discs — for the walls too) for the mean soft radius R (mm), which sets the
    node spacing h = 2πR / nb, the candidate margin R/4 and the laws' onset widths h/penalty."""
    res = scene.resolution
    G0 = soft_shear_modulus(scene.soft_material)
    h = 2.0 * np.pi * R / len(layout.mesh.boundary)
    k_node = np.full(len(layout.mesh.boundary), res.penalty * G0)      # per boundary node (uniform ring)
    margin = 0.25 * R
    # smoothing width of the contact law: the penetration a node force G0·h causes
    w_soft, w_hard = res.smoothing * h / res.penalty, res.smoothing * h / res.penalty_hard
    k_bodies = node_stiffness(scene, layout, res.penalty, res.penalty_hard) if layout.hard_bodies else k_node
    contact = [NodeSegmentContact(layout, space, k_bodies, margin, depth=0.25 * R, width=w_soft)]
    if layout.n_hard:
        contact[:0] = [NodeCircleContact(layout, space, k_node, margin, w_soft, samples=res.contact_samples),
                       HardHardContact(layout, space, res.penalty_hard * G0, margin, w_hard)]
    return contact, k_bodies
