"""Quasi-static loading of a scene: increments of F̄app(ε), Newton per increment.

Each increment: affine predictor x ← F̄(ε) F̄(ε_prev)⁻¹ x (warm start), contact
candidates refreshed, Newton (minimiser.py) to ‖f‖∞ < force_tol·G0·h.  An increment
that does not converge is retried with half the step (up to ``max_cutbacks``); if it
still fails it is reported (``converged`` False with its strain) and the run goes on
from the best state found.  One node of the first soft disc is pinned (the periodic
energy is translation invariant; pinning removes that null mode and nothing else).
A seeded rigid jitter of every body (``scene.perturbation_mm``, ``scene.seed``) lets
symmetric starts choose a branch.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..documents import Scene
from ..errors import InputError, SolverError
from ..geometry.loading import applied_gradient, loading_frame
from . import minimiser
from .effects import derive_effects, hard_is_deformable, has_friction, soft_shear_modulus
from .contacts import contact_pieces
from .elasticity import elastic_pieces
from .fixture import build_fixture_system, fixture_pattern_matcher
from .friction import Friction
from .hold import Hold
from .kernels import compilations
from .imperfections import apply_imperfections
from .layout import Layout
from .mesh import disc_mesh
from .observables import TRANSFORMED_FRACTION, loading_stress, macro_stress, order_parameter, partner_counts
from .path import strain_schedule
from .pattern_match import MATCH_TRANSFORMED, pattern_match
from .space import PeriodicCell
from .system import System, step_limit

__all__ = ["Result", "build_system", "simulate"]

_EXTEND = 4          # a solve still falling may run to 4 × max_iterations (_still_falling)
_PROGRESS = 1e-5     # … while its last max_iterations/4 iterations gave ≥ 1e-5 of its energy drop
#: a fixture increment with |σ_eng| below this fraction of G0 carried no load (``_no_load_note``)
NO_LOAD_FRACTION = 1e-3


@dataclass(frozen=True)
class Result:
    """A run.  Arrays are per increment k (the initial state excluded).

    strain : (k,) ε_eng; stress_MPa : (k,) σ_eng = P̄*₁₁ (negative in compression);
    P_bar : (k, 2, 2) MPa; order_parameter, paired_fraction : (k,); min_hard_gap_mm : (k,);
    converged : (k,) bool; iterations : (k,) Newton iterations; energy_histories : per increment,
    one (iterations + 1,) array of energies per Newton solve (a cut-back increment has
    several), N·mm per mm of thickness;
    frames : list of (strain, positions (n_points, 2), F̄) snapshots; timings : seconds per effect.
    """

    effects: tuple[str, ...]
    strain: np.ndarray
    stress_MPa: np.ndarray
    P_bar: np.ndarray
    order_parameter: np.ndarray
    paired_fraction: np.ndarray
    min_hard_gap_mm: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    energy_histories: list
    frames: list
    layout: Layout
    space: PeriodicCell
    timings: dict
    wall_time_s: float
    seed: int
    n_dof: int
    warnings: tuple[str, ...] = field(default=())
    pattern_match: np.ndarray | None = None       # (k,) s: 0 squeezed start … 1 target pattern
    target_partners: int | None = None            # hard partners per hard disc in the target branch
    partner_fraction: np.ndarray | None = None    # (k,) share of hard discs with that many partners
    compiled: bool = False                        # the run compiled kernels (numba's one-time cost is in wall_time_s)

    @property
    def criterion(self) -> str:
        if self.pattern_match is None:
            return f"dimer fraction ≥ {TRANSFORMED_FRACTION} at the most compressed state"
        extra = (f" and ≥ {TRANSFORMED_FRACTION:.0%} of hard discs with {self.target_partners} hard partner(s)"
                 " as in the target" if self.target_partners else "")
        return f"pattern match s ≥ {MATCH_TRANSFORMED} at the most compressed state{extra}"

    @property
    def transformed(self) -> bool:
        """At the most compressed state the pattern matches the target (``criterion`` says how)."""
        k = int(np.argmin(self.strain))
        if self.pattern_match is None:
            return bool(self.order_parameter[k] >= TRANSFORMED_FRACTION)
        ok = self.pattern_match[k] >= MATCH_TRANSFORMED
        if self.target_partners:
            ok = ok and self.partner_fraction[k] >= TRANSFORMED_FRACTION
        return bool(ok)

    def first_touch_strain(self) -> float | None:
        """ε at the first increment with a hard–hard contact (gap ≤ 0), or None."""
        hit = np.flatnonzero(self.min_hard_gap_mm <= 0.0)
        return float(self.strain[hit[0]]) if len(hit) else None

    def time_shares(self) -> dict[str, float]:
        total = sum(self.timings.values()) or 1.0
        return {k: v / total for k, v in sorted(self.timings.items(), key=lambda kv: -kv[1])}

    def to_dict(self) -> dict:
        return {
            "effects": list(self.effects),
            "strain": self.strain.tolist(),
            "stress_MPa": self.stress_MPa.tolist(),
            "P_bar_MPa": self.P_bar.tolist(),
            "transformed": self.transformed,
            "criterion": self.criterion,
            "order_parameter": self.order_parameter.tolist(),
            "pattern_match": None if self.pattern_match is None else   # NaN: no interior hard disc (fixture)
            [v if np.isfinite(v) else None for v in self.pattern_match.tolist()],
            "target_partners": self.target_partners,
            "paired_fraction": self.paired_fraction.tolist(),
            "min_hard_gap_mm": [g if np.isfinite(g) else None for g in self.min_hard_gap_mm.tolist()],
            "first_hard_touch_strain": self.first_touch_strain(),
            "converged": self.converged.tolist(),
            "not_converged_strains": self.strain[~self.converged].tolist(),
            "iterations": self.iterations.tolist(),
            "time_shares": self.time_shares(),
            "wall_time_s": self.wall_time_s,
            "compiled_kernels": self.compiled,
            "seed": self.seed,
            "n_dof": self.n_dof,
            "warnings": list(self.warnings),
        }


#: the most unknowns a scene may give the simulator: the paper's specimen has 5754 at the defaults
#: and a 17 × 18 cell at 8 rings 133 000 (22 s); a 1 × 3000 cell's 1.3 million ran the machine's
#: 24 GB out before its first increment
MAX_SIM_DOF = 400_000


def check_scene_size(scene: Scene) -> int:
    """The scene's unknowns, about (every meshed body a full disc of ``rings`` rings: 1 + 3r(r + 1)
    nodes; a rigid hard disc 3); ``InputError`` naming them and what is valid above MAX_SIM_DOF,
    before anything is built."""
    r = scene.resolution.rings
    n_soft = sum(d.kind == "L" for d in scene.discs) + len(scene.parts)
    n_hard = len(scene.discs) + len(scene.parts) - n_soft
    meshed_hard = hard_is_deformable(scene)
    dof = 2 * (n_soft + (n_hard if meshed_hard else 0)) * (1 + 3 * r * (r + 1)) + (0 if meshed_hard else 3 * n_hard)
    if dof > MAX_SIM_DOF:
        raise InputError(f"the scene's {n_soft + n_hard} bodies at {r} rings would give the simulator about "
                         f"{dof:,} unknowns, above its limit of {MAX_SIM_DOF:,}; valid: fewer cells (granular scene "
                         "--cells), fewer rings (--rings) or a smaller specimen")
    return dof


def build_system(scene: Scene) -> tuple[System, np.ndarray]:
    """The energy pieces of ``scene`` and the (jittered) start positions (n_points, 2)."""
    derive_effects(scene)
    check_scene_size(scene)
    if scene.geometry == "fixture":
        return build_fixture_system(scene)
    disc_c = np.array([(d.x, d.y) for d in scene.discs], dtype=float)
    disc_r = np.array([d.radius for d in scene.discs], dtype=float)
    kinds = np.array([d.kind for d in scene.discs])
    disc_c, disc_r = apply_imperfections(disc_c, disc_r, scene.imperfections)
    soft, hard = kinds == "L", kinds == "S"
    if not soft.any():
        raise InputError("scene has no soft (L) disc; the simulator needs at least one")
    res = scene.resolution
    mesh = disc_mesh(1.0, res.rings)
    if hard_is_deformable(scene):                      # the hard discs meshed, after the soft ones
        layout = Layout(mesh, np.vstack([disc_c[soft], disc_c[hard]]), np.concatenate([disc_r[soft], disc_r[hard]]),
                        np.zeros((0, 2)), np.zeros(0), hard_bodies=int(hard.sum()))
    else:
        layout = Layout(mesh, disc_c[soft], disc_r[soft], disc_c[hard], disc_r[hard], rotations=has_friction(scene))
    L0 = np.column_stack([scene.a1, scene.a2])
    if abs(np.linalg.det(L0)) <= 0:
        raise InputError(f"scene cell a1 = {scene.a1}, a2 = {scene.a2} is degenerate")
    space = PeriodicCell(L0)
    G0 = soft_shear_modulus(scene.soft_material)
    R = float(layout.soft_radii[: layout.n_soft_bodies].mean())
    h = 2.0 * np.pi * R / len(mesh.boundary)
    contact, _ = contact_pieces(scene, layout, space, R)
    pieces = [*elastic_pieces(scene, layout), *contact]
    if has_friction(scene):
        pieces.append(Friction(space, [(c, scene.mu_particle) for c in contact], eps=h / res.penalty))
    system = System(layout, space, pieces)
    x = layout.reference_points()
    if scene.perturbation_mm > 0:
        rng = np.random.default_rng(scene.seed)
        jit_soft = rng.standard_normal((layout.n_soft, 2)) * scene.perturbation_mm
        jit_hard = rng.standard_normal((layout.n_hard, 2)) * scene.perturbation_mm
        x[: layout.n_soft_nodes] += np.repeat(jit_soft, layout.n_mesh, axis=0)
        x[layout.hard_points()] += jit_hard
    system.force_scale = G0 * h
    system.max_step = step_limit(layout, h)
    return system, x


def _solve_increment(system: System, x: np.ndarray, tol: float, max_it: int, free: np.ndarray):
    fn = system.energy
    t0, before = time.perf_counter(), sum(system.timings.values())
    local = np.zeros(system.layout.n_points, dtype=bool)
    local[system.layout.n_geometric:] = True              # the hard discs' turns (friction)
    relax = system.relax_turns if system.layout.rotations else None
    state = minimiser.init(x.ravel(), fn, free, np.repeat(local, 2), relax)
    energies = [state.energy]
    while np.max(np.abs(state.grad)) > tol and (state.iterations < max_it or _still_falling(energies, max_it)):
        state = minimiser.step(state, fn, system.max_step)
        if state.failed:
            break
        energies.append(state.energy)
        if state.step_norm < 1e-12:
            break
    ok = bool(np.max(np.abs(state.grad)) <= tol)
    # what the pieces did not spend: sparse factorisation, line search bookkeeping
    system.timings["solver"] += (time.perf_counter() - t0) - (sum(system.timings.values()) - before)
    return state.x.reshape(-1, 2), ok, state.iterations, np.array(energies)


def _held(system: System, hold: Hold, free: np.ndarray, k: int) -> np.ndarray:
    """Newton's unknowns for increment ``k`` under the holding step (effect ``hold``), with
    ``system.pinned`` to match (the pinned rows of its Hessians)."""
    t0 = time.perf_counter()
    free_k = hold.free_at(free, k)
    system.pinned = np.flatnonzero(~free_k)
    system.timings[hold.name] = system.timings.get(hold.name, 0.0) + time.perf_counter() - t0
    return free_k


def _still_falling(energies: list, max_it: int) -> bool:
    """Past ``max_it`` iterations, whether a solve goes on: up to ``_EXTEND``·max_it while the
    last max_it/4 iterations still lowered the energy by ≥ ``_PROGRESS`` of its whole drop
    so far — a snap (the specimen rearranging, hundreds of steady iterations) converges
    instead of being cut back and restarted from the increment's start, which throws the
    progress away and meets the same snap.  A solve that gains less than that stops at
    max_it; one that keeps falling but never converges costs up to 4× before each cut-back."""
    n = len(energies) - 1
    if n >= _EXTEND * max_it:
        return False
    window = max(max_it // 4, 1)
    drop = energies[0] - energies[-1]
    return drop > 0 and energies[-1 - window] - energies[-1] >= _PROGRESS * drop


def _friction_passes(system: System, passes: int, x_start, F_start, x, F, solve):
    """``SceneResolution.friction_passes``: up to ``passes`` re-solves of a converged increment
    x_start → x with the friction lagged from x (``Friction.anchor(contacts_at=)``), each from
    the last solution; they stop early when one needs no iteration (the fixed point reached
    to the force tolerance).  A pass that does not converge is dropped — the state before it
    is an equilibrium of the last lag — and said.  Returns (x, iterations, energy
    histories, note or None)."""
    friction = next((p for p in system.pieces if isinstance(p, Friction)), None)
    its, hists = 0, []
    if friction is None:
        return x, its, hists, None
    for k in range(passes):
        lag = friction.lagged()                           # the lag x is an equilibrium of
        t0 = time.perf_counter()
        friction.anchor(x_start, F_start, contacts_at=(x, F))
        system.timings[friction.name] += time.perf_counter() - t0
        system.hints_changed()                            # the lag's contacts: the pattern's hint
        xn, ok, n, hist = solve(x)
        its += n
        hists.append(hist)
        if not ok:                                        # back to that lag, as it was (not rebuilt
            friction.restore(lag)                         # from candidate lists the pass has moved)
            system.hints_changed()
            return x, its, hists, f"friction pass {k + 1} did not converge; the state before it is kept"
        x = xn
        if n == 0:
            break
    return x, its, hists, None


def _start(system: System, x_base, F_base, F, d_eps, velocity, at_rest: bool = False) -> np.ndarray:
    """Newton's start for the increment to F (``system.F_bar``): the secant or the affine
    prediction, whichever has the lower energy (after an event — a hard disc slipping into
    place — the secant overshoots and its start costs dozens of damped iterations); the
    affine one if the secant inverts an element.  Contact lists are left built at the start.
    ``at_rest``: x_base is the scene's stress-free start (``System.anchor``)."""
    n_geo = system.layout.n_geometric
    system.anchor(x_base, F_base, at_rest)
    best, listed = None, None
    for v in ((velocity, None) if velocity is not None else (None,)):
        t0 = time.perf_counter()
        xp = _predict(x_base, F_base, F, d_eps, v, n_geo)
        system.timings[system.space.name] += time.perf_counter() - t0
        system.refresh(xp)
        listed = xp
        try:
            E = system.energy(xp.ravel(), 1)[0]
        except FloatingPointError:
            continue
        if best is None or E < best[0]:
            best = (E, xp)
    xp = _predict(x_base, F_base, F, d_eps, None, n_geo) if best is None else best[1]
    if xp is not listed:                           # the lists were last built at the other start
        system.refresh(xp)
    return xp


def _predict(x: np.ndarray, F_old: np.ndarray, F_new: np.ndarray, d_eps: float, velocity, n_geometric: int):
    """Warm start: affine map of the converged state's positions (the first n_geometric
    points; rotations are not mapped) plus the last increment's non-affine rate (secant)
    times the strain step."""
    xp = x.copy()
    xp[:n_geometric] = x[:n_geometric] @ (F_new @ np.linalg.inv(F_old)).T
    return xp if velocity is None else xp + velocity * d_eps


def simulate(scene: Scene, progress=None) -> Result:
    """Run ``scene`` along its strain path; see the module docstring.  ``progress(fraction,
    text)``, if given, is called after every increment (fraction of the increments done; text
    e.g. "ε = -0.050, 34 iterations")."""
    t_start, compiled_before = time.perf_counter(), compilations()
    effects = derive_effects(scene)
    system, x = build_system(scene)
    layout, space = system.layout, system.space
    res = scene.resolution
    tol = res.force_tol * system.force_scale
    free = space.free_dofs(layout.n_dof)              # unit cell: node 0 of soft disc 0 pinned
    if layout.rotations:
        free[2 * layout.rotation_points() + 1] = False   # a rotation point's y is not a dof
    system.pinned = np.flatnonzero(~free)
    theta = scene.loading.theta_deg
    Q = loading_frame(theta)
    hard_idx, hard_r = layout.hard_disc_points(), layout.hard_disc_radii     # rigid or meshed (centre nodes)
    out = {k: [] for k in ("strain", "stress", "P", "op", "paired", "gap", "conv", "it", "hist", "match", "partners")}
    goal = _target(scene)
    match = _matcher(scene, layout, space, goal)
    frames = [(0.0, x.copy(), np.eye(2))]
    F_prev, eps_prev = np.eye(2), 0.0
    velocity = None          # non-affine part of dx/dε from the last converged increment
    warnings = []
    schedule = strain_schedule(scene.loading.path, scene.loading.d_strain, scene.loading.hold_strain)
    hold = Hold(layout, scene.loading.hold_strain, schedule) if "hold" in effects else None
    at_rest = True           # x is still the stress-free start: its contacts carry no force
    for k, eps in enumerate(schedule):
        sub = [eps]
        x_base, F_base, eps_base = x, F_prev, eps_prev
        done_ok = True
        cutbacks = 0
        its_total, hist_all = 0, []
        while sub:
            target = sub[0]
            F = applied_gradient(theta, target)
            system.F_bar = F
            xp = _start(system, x_base, F_base, F, target - eps_base, velocity, at_rest)
            free_k = free if hold is None else _held(system, hold, free, k)
            try:
                xn, ok, its, hist = _solve_increment(system, xp, tol, res.max_iterations, free_k)
            except FloatingPointError:       # even the start inverts an element
                xn, ok, its, hist = xp, False, 0, np.zeros(0)
            its_total += its
            hist_all.append(hist)
            if ok and res.friction_passes:
                xn, its, hists, note = _friction_passes(system, res.friction_passes, x_base, F_base, xn, F,
                                                        lambda xs: _solve_increment(system, xs, tol, res.max_iterations,
                                                                                    free_k))
                its_total += its
                hist_all.extend(hists)
                if note:
                    warnings.append(f"increment to ε = {target:.4f}: {note}")
            if not ok and cutbacks < res.max_cutbacks:
                cutbacks += 1
                mid = 0.5 * (eps_base + target)
                sub = [mid] + sub
                continue
            if not ok:
                done_ok = False
            if ok:
                velocity = (xn - _predict(x_base, F_base, F, 0.0, None, layout.n_geometric)) / (target - eps_base)
            x_base, F_base, eps_base = xn, F, target
            at_rest = False
            sub.pop(0)
        x, F_prev, eps_prev = x_base, F_base, eps_base
        if not done_ok:
            warnings.append(f"increment to ε = {eps:.4f} did not converge")
        if not np.all(np.isfinite(x)):
            raise SolverError(f"positions became non-finite at ε = {eps:.4f}")
        P = macro_stress(system.dW_dF(x), space)
        dimer, paired, gap = order_parameter(x[hard_idx], hard_r, space, F_prev) \
            if layout.n_hard_discs else (0.0, 0.0, np.inf)
        if goal is not None:
            initial, final, chi, n_partners = goal
            out["match"].append(match(x, F_prev))
            if n_partners:
                counts, _ = partner_counts(x[hard_idx], hard_r, space, F_prev)
                out["partners"].append(float(np.mean(counts == n_partners)))
        out["strain"].append(eps)
        out["stress"].append(loading_stress(P, Q)[0, 0])
        out["P"].append(P)
        out["op"].append(dimer)
        out["paired"].append(paired)
        out["gap"].append(gap)
        out["conv"].append(done_ok)
        out["it"].append(its_total)
        out["hist"].append(tuple(hist_all))
        if (k + 1) % scene.snapshot_every == 0:
            frames.append((eps, x.copy(), F_prev.copy()))
        if progress is not None:
            progress((k + 1) / len(schedule), f"ε = {eps:.3f}, {its_total} iterations"
                     + ("" if done_ok else ", not converged"))
    if scene.geometry == "fixture":
        note = _no_load_note(out["strain"], out["stress"], soft_shear_modulus(scene.soft_material))
        if note:
            warnings.append(note)
    if frames[-1][0] != out["strain"][-1]:
        frames.append((out["strain"][-1], x.copy(), F_prev.copy()))
    return Result(
        effects=effects, strain=np.array(out["strain"]), stress_MPa=np.array(out["stress"]),
        P_bar=np.array(out["P"]), order_parameter=np.array(out["op"]), paired_fraction=np.array(out["paired"]),
        min_hard_gap_mm=np.array(out["gap"]), converged=np.array(out["conv"]), iterations=np.array(out["it"]),
        energy_histories=out["hist"], frames=frames, layout=layout, space=space,
        timings=dict(system.timings), wall_time_s=time.perf_counter() - t_start, seed=scene.seed,
        n_dof=layout.n_dof, warnings=tuple(warnings),
        pattern_match=np.array(out["match"]) if goal is not None else None,
        target_partners=goal[3] if goal is not None else None,
        partner_fraction=np.array(out["partners"]) if goal is not None and goal[3] else None,
        compiled=compilations() > compiled_before,
    )


def _no_load_note(strain, stress, G0: float) -> str | None:
    """One warning naming the increments at which a fixture scene's specimen carried no load
    (|σ_eng| < ``NO_LOAD_FRACTION``·G0), or None.  The paper's specimen does so to ε ≈ −0.04 at
    every built-in mesh, a mechanism of the discretised packing at no load, where CalculiX's
    carries load from the start — most of the difference between the two (docs/sim.md, tenth
    session), so a user reading σ_eng there is told."""
    e, s = np.asarray(strain, float), np.asarray(stress, float)
    idle = (e < 0.0) & (np.abs(s) < NO_LOAD_FRACTION * G0)
    if not idle.any():
        return None
    where = (f"ε = {e[idle].max():.3f}" if idle.sum() == 1 else f"ε = {e[idle].max():.3f} … {e[idle].min():.3f}")
    n = int(idle.sum())
    return (f"the specimen carried no load (|σ_eng| < {NO_LOAD_FRACTION * G0:.1e} MPa) at {n} of {len(e)} "
            f"increment{'' if len(e) == 1 else 's'}, {where}: its packing rearranges there as a "
            "mechanism at no load; on the paper's specimen CalculiX's carries load from the start, and this "
            "is most of the difference between the two (docs/sim.md, \"Not done (fixture)\")")


def _matcher(scene: Scene, layout: Layout, space, goal):
    """(x, F̄) -> pattern match s of the state, chosen once for the scene's space."""
    if goal is None:
        return None
    initial, final, chi, _ = goal
    if not space.periodic:
        return fixture_pattern_matcher(scene, layout, space, initial, final, chi)
    soft, hard = layout.centre_nodes()[: layout.n_soft_bodies], layout.hard_disc_points()
    return lambda x, F: pattern_match(x[soft], x[hard], space.lattice(F),
                                      F, initial, final, chi)


def _target(scene: Scene):
    """(initial, final, χ, hard partners per hard disc in the target branch or None) from the
    scene's source design; None when the scene does not say which pair it loads."""
    src = scene.source or {}
    pair, chi = src.get("pair"), src.get("chi")
    if not pair or chi is None:
        return None
    from ..geometry import family, parse_pair

    initial, final = parse_pair(str(pair))
    cell = family(final).cell(float(chi))
    small = [k == "S" for k in cell.kinds]
    ss = sum(1 for i, j, *_ in cell.contacts if small[i] and small[j])
    n = 2 * ss // max(sum(small), 1)
    return initial, final, float(chi), (n or None)
