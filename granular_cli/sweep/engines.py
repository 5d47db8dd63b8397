"""What one case runs: ``builtin`` (the quasi-static simulator), ``calculix`` (the FE unit cell),
or ``geometry`` (θ and densities only, no mechanics).  ``run_case`` never raises: a failing
case comes back as a row with its error, so the sweep goes on."""

from __future__ import annotations

import time
import traceback

import numpy as np

from .cases import Case

__all__ = ["ENGINES", "run_case", "case_design", "SIGMA_AT"]

ENGINES = ("builtin", "calculix", "geometry")
#: strains at which σ_eng is reported in the results (interpolated on the run's increments)
SIGMA_AT = (-0.05, -0.10, -0.15, -0.20, -0.25, -0.30)


def case_design(case: Case):
    """The design of a case; a θ override replaces the design's θ and F̄app."""
    from ..geometry.design import make_design
    from ..geometry.loading import applied_gradient

    d = make_design(case.pair, case.chi, strain=case.strain)
    if case.theta_deg is not None:
        F = applied_gradient(case.theta_deg, case.strain)
        d = d.model_copy(update={"theta_deg": case.theta_deg, "F_app": tuple(tuple(map(float, r)) for r in F)})
    return d


def _sigma_at(strain: np.ndarray, stress: np.ndarray) -> dict:
    out = {}
    order = np.argsort(strain)
    for e in SIGMA_AT:
        if strain.min() - 1e-12 <= e <= 0:
            out[f"{e:g}"] = float(np.interp(e, strain[order], stress[order]))
    return out


def _builtin(case: Case, db) -> dict:
    from ..materials import read_db
    from ..sim.scene import scene_from_design
    from ..sim.simulate import simulate

    d = case_design(case)
    mats = read_db(db)
    scene = scene_from_design(d, mats.get(d.soft_material), mats.get(d.hard_material), cells=case.cells,
                              strain=case.strain, mu=case.mu or 0.0)
    r = simulate(scene)
    k = int(np.argmin(r.strain))
    op = r.pattern_match[k] if r.pattern_match is not None else r.order_parameter[k]
    return {"transformed": r.transformed, "order_parameter": float(op),
            "first_hard_touch_strain": r.first_touch_strain(), "sigma_MPa": _sigma_at(r.strain, r.stress_MPa),
            "converged": bool(np.all(r.converged)), "theta_deg": d.theta_deg}


def _calculix(case: Case, db) -> dict:
    from ..decks import run_unit_cell
    from ..geometry.loading import applied_gradient
    from ..materials import friction, read_db
    from ..sim.pattern_match import MATCH_TRANSFORMED, pattern_match

    d = case_design(case)
    mats = read_db(db)
    r = run_unit_cell(d, cells=case.cells, mesh_mm=case.mesh_mm, strain=case.strain,
                      mu=friction("particle-particle") if case.mu is None else case.mu, soft=mats.get(d.soft_material),
                      hard=mats.get(d.hard_material))
    strain, stress = np.asarray(r.strain), np.asarray(r.stress_MPa)
    s = None
    if len(r.centroid_strain):
        # the same order parameter as the built-in engine, on CalculiX's deformed centroids
        eps = float(r.centroid_strain[-1])
        F = applied_gradient(d.theta_deg, eps)
        kinds = np.array(r.kinds)
        a1, a2 = np.array(d.initial_cell.a1), np.array(d.initial_cell.a2)
        lattice = F @ np.column_stack([case.cells[0] * a1, case.cells[1] * a2])
        c = r.centroids[-1]
        s = pattern_match(c[kinds == "L"] / d.radius_mm, c[kinds == "S"] / d.radius_mm, lattice / d.radius_mm,
                          F, d.initial, d.final, d.chi)
    return {"transformed": None if s is None else bool(s >= MATCH_TRANSFORMED), "order_parameter": s,
            "first_hard_touch_strain": None, "sigma_MPa": _sigma_at(strain, stress) if len(strain) else {},
            "converged": bool(r.converged), "theta_deg": d.theta_deg}


def _geometry(case: Case, db) -> dict:
    d = case_design(case)
    return {"transformed": None, "order_parameter": d.density_final - d.density_initial,
            "first_hard_touch_strain": None, "sigma_MPa": {}, "converged": True, "theta_deg": d.theta_deg}


_RUN = {"builtin": _builtin, "calculix": _calculix, "geometry": _geometry}


def run_case(case: dict, db: str | None = None) -> dict:
    """Run one case (given as ``Case.to_dict()``, so it pickles to any worker) into a results row."""
    c = Case(**{**case, "cells": tuple(case["cells"])})
    row = {"case_id": c.case_id, "pair": c.pair, "engine": c.engine, "chi": c.chi, "theta_deg": c.theta_deg,
           "strain": c.strain, "cells": f"{c.cells[0]}x{c.cells[1]}", "error": ""}
    t0 = time.perf_counter()
    try:
        row.update(_RUN[c.engine](c, db))
    except Exception as exc:  # recorded, not raised: one bad case must not stop a sweep
        last = traceback.extract_tb(exc.__traceback__)[-1]
        row["error"] = f"{type(exc).__name__}: {exc} (at {last.name}:{last.lineno})".replace("\n", " ")
    row["wall_time_s"] = time.perf_counter() - t0
    return row
