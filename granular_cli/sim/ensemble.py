"""One scene over several seeds: how far σ_eng(ε) moves with the seeded jitter (``granular
simulate SCENE --seeds 0-7``).

A scene's bodies start moved by a seeded jitter (``Scene.perturbation_mm``, ``Scene.seed``) and
scattered by its seeded imperfections; on the full specimen the path branches with it — the
defaults' RMS against CalculiX runs 11–21 % over seeds 0–7 while one seed gives one figure
(docs/sim.md, "Which level to pick").  ``run_seeds`` runs the same scene once per seed (in
worker processes when asked) and ``Ensemble`` holds every seed's curve and what a reader wants of
them: the median, the range and the spread at the most compressive strain.  Each seed's run is
the one ``simulate`` gives on the scene ``granular scene … --seed N`` writes (``with_seed``: the
jitter's and every imperfection's seed set to N), bit for bit (tested).
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

import numpy as np

__all__ = ["Ensemble", "run_seeds", "with_seed", "ensemble_figure", "default_workers", "from_result", "MAX_SEEDS",
           "MAX_WORKERS", "parse_seeds"]

#: the most seeds one ensemble runs (the paper's specimen at the defaults: ≈ 5 s a seed on one core)
MAX_SEEDS = 64
#: the most worker processes an ensemble starts
MAX_WORKERS = 64
#: the largest seed (numpy's generators take any integer ≥ 0; a scene document stores ≤ 2³¹ − 1)
MAX_SEED = 2**31 - 1


def parse_seeds(text: str, name: str = "--seeds") -> list[int]:
    """``"0-7"`` (a range, ends included) or ``"0,2,5"`` (a list) -> the distinct seeds in order;
    ``InputError`` naming the value and what is valid otherwise."""
    from ..errors import InputError

    valid = f"valid: seeds 0 … {MAX_SEED} as a range like 0-7 or a list like 0,2,5, at most {MAX_SEEDS} of them"
    t = text.strip()

    def number(v: str) -> int:             # digits only: int() also reads '1_0', '+3' and '٣'
        v = v.strip()
        if not (v.isascii() and v.isdigit()):
            raise ValueError(v)
        return int(v)

    try:
        if "-" in t and "," not in t:
            lo, hi = (number(v) for v in t.split("-"))
            if lo > hi:
                raise ValueError(t)
            count = hi - lo + 1
            seeds = list(range(lo, hi + 1)) if count <= MAX_SEEDS else None
        else:
            seeds = [number(v) for v in t.split(",")]
            count = len(seeds)
    except ValueError:
        raise InputError(f"{name} = {text!r}; {valid}") from None
    if count > MAX_SEEDS:
        raise InputError(f"{name} = {text!r} asks for {count} seeds; {valid}")
    if not seeds or min(seeds) < 0 or max(seeds) > MAX_SEED:
        raise InputError(f"{name} = {text!r}; {valid}")
    if len(set(seeds)) != len(seeds):
        raise InputError(f"{name} = {text!r} names a seed twice; {valid}")
    return seeds


@dataclass(frozen=True)
class Ensemble:
    """Every seed's σ_eng(ε) of one scene: ``stress_MPa`` (seeds, increments) on the shared
    ``strain`` schedule, and per seed the Newton iterations, whether every increment converged,
    whether the hard discs transformed, and its run's own wall time."""

    seeds: tuple[int, ...]
    strain: np.ndarray
    stress_MPa: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray
    transformed: np.ndarray
    seed_wall_s: np.ndarray
    effects: tuple[str, ...]
    n_dof: int
    wall_time_s: float
    workers: int

    @property
    def median(self) -> np.ndarray:
        return np.median(self.stress_MPa, axis=0)

    @property
    def low(self) -> np.ndarray:
        """The least compressive stress of the seeds at each increment (σ < 0 is compression)."""
        return self.stress_MPa.max(axis=0)

    @property
    def high(self) -> np.ndarray:
        """The most compressive stress of the seeds at each increment."""
        return self.stress_MPa.min(axis=0)

    @property
    def peak(self) -> int:
        """The increment of the most compressive strain (the last one unless the path unloads)."""
        return int(np.argmin(self.strain))

    def spread(self) -> float:
        """The seeds' range of σ_eng at the most compressive strain over the median's magnitude
        there (a fraction; NaN when the median is 0)."""
        k = self.peak
        m = abs(float(self.median[k]))
        return float(self.low[k] - self.high[k]) / m if m > 0 else float("nan")

    def to_dict(self) -> dict:
        spread = self.spread()
        return {"seeds": list(self.seeds), "effects": list(self.effects), "n_dof": self.n_dof,
                "strain": self.strain.tolist(),
                "stress_MPa": {"median": self.median.tolist(), "least": self.low.tolist(),
                               "most": self.high.tolist(), "per_seed": self.stress_MPa.tolist()},
                "peak_strain": float(self.strain[self.peak]),
                "spread_at_peak_strain": spread if np.isfinite(spread) else None,
                "iterations": self.iterations.tolist(), "converged": self.converged.tolist(),
                "transformed": self.transformed.tolist(), "seed_wall_time_s": self.seed_wall_s.tolist(),
                "wall_time_s": self.wall_time_s, "workers": self.workers}


def _run_one(scene_json: str, seed: int) -> dict:
    """One seed's run (a worker process's task: the scene travels as its JSON)."""
    from .. import one_blas_thread

    one_blas_thread()
    from ..documents import Scene
    from .simulate import simulate

    r = simulate(with_seed(Scene.model_validate_json(scene_json), seed))
    return {"seed": seed, "strain": r.strain.tolist(), "stress": r.stress_MPa.tolist(),
            "iterations": int(np.sum(r.iterations)), "converged": bool(np.all(r.converged)),
            "transformed": bool(r.transformed), "wall": float(r.wall_time_s), "effects": list(r.effects),
            "n_dof": int(r.n_dof)}


def with_seed(scene, seed: int):
    """``scene`` as ``granular scene … --seed N`` writes it for N = ``seed``: the jitter's seed and
    every imperfection's."""
    imps = tuple(i.model_copy(update={"seed": seed}) for i in scene.imperfections)
    return scene.model_copy(update={"seed": seed, "imperfections": imps})


def _failed(seed: int, exc: BaseException):
    """The error of one seed's run, named by its seed (the project's errors keep their kind)."""
    from ..errors import GranularError

    if isinstance(exc, GranularError):
        return type(exc)(f"seed {seed}: {exc}")
    return exc


def run_seeds(scene, seeds: list[int], *, workers: int = 1, progress=None) -> Ensemble:
    """Run ``scene`` once per seed of ``seeds`` (``with_seed``: its jitter's and its imperfections'
    seeds replaced), ``workers`` processes at a time (1: in this process).  ``progress(fraction,
    text)`` after each seed.  A seed whose run fails stops the rest with its error, named by the
    seed."""
    from ..errors import SolverError

    t0 = time.perf_counter()
    text = scene.model_dump_json()
    runs: dict[int, dict] = {}

    def done(run):
        runs[run["seed"]] = run
        if progress is not None:
            progress(len(runs) / len(seeds), f"seed {run['seed']}: {run['iterations']} iterations "
                                              f"({len(runs)} of {len(seeds)})")

    workers = max(1, min(int(workers), len(seeds)))
    if workers == 1:
        for s in seeds:
            try:
                run = _run_one(text, s)
            except Exception as exc:
                raise _failed(s, exc) from None
            done(run)
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed
        from concurrent.futures.process import BrokenProcessPool

        # spawned, not forked: a worker imports the simulator afresh (numba's cache loads in a
        # fraction of a second) instead of inheriting this process's threads and signal handlers
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
        try:
            futures = {pool.submit(_run_one, text, s): s for s in seeds}
            for fut in as_completed(futures):
                try:
                    run = fut.result()
                except BrokenProcessPool:
                    left = [s for s in seeds if s not in runs]
                    named = ", ".join(map(str, left[:5])) + (f" and {len(left) - 5} more" if len(left) > 5 else "")
                    raise SolverError(f"a worker process ended without its result (killed, or out of memory) with "
                                      f"seed{'s' if len(left) > 1 else ''} {named} still to run; the {len(runs)} "
                                      "finished are not kept — rerun, with fewer --workers if memory is short"
                                      ) from None
                except Exception as exc:
                    raise _failed(futures[fut], exc) from None
                done(run)
        finally:                           # an error or an interrupt: the seeds not started are dropped
            pool.shutdown(wait=True, cancel_futures=True)
    ordered = [runs[s] for s in seeds]
    strain = np.array(ordered[0]["strain"])
    for r in ordered[1:]:                  # the schedule is the scene's loading's, whatever the seed
        if not np.array_equal(r["strain"], strain):
            raise SolverError(f"seed {r['seed']} ran the strain schedule {r['strain']} against seed "
                              f"{ordered[0]['seed']}'s {strain.tolist()}: not one scene")
    return Ensemble(seeds=tuple(seeds), strain=strain, stress_MPa=np.array([r["stress"] for r in ordered]),
                    iterations=np.array([r["iterations"] for r in ordered]),
                    converged=np.array([r["converged"] for r in ordered]),
                    transformed=np.array([r["transformed"] for r in ordered]),
                    seed_wall_s=np.array([r["wall"] for r in ordered]), effects=tuple(ordered[0]["effects"]),
                    n_dof=ordered[0]["n_dof"], wall_time_s=time.perf_counter() - t0, workers=workers)


def from_result(r) -> Ensemble:
    """A single run (``simulate``'s Result) as an ensemble of its one seed (for its plot)."""
    return Ensemble(seeds=(r.seed,), strain=np.asarray(r.strain), stress_MPa=np.asarray(r.stress_MPa)[None, :],
                    iterations=np.array([int(np.sum(r.iterations))]), converged=np.array([bool(np.all(r.converged))]),
                    transformed=np.array([bool(r.transformed)]), seed_wall_s=np.array([r.wall_time_s]),
                    effects=tuple(r.effects), n_dof=int(r.n_dof), wall_time_s=float(r.wall_time_s), workers=1)


def default_workers(n_seeds: int) -> int:
    """One worker per core, at most one per seed."""
    return max(1, min(n_seeds, os.cpu_count() or 1))


def ensemble_figure(ens: Ensemble, title: str = ""):
    """σ_eng(ε) of every seed (thin), their median (thick) and range (shaded)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    eps = np.concatenate([[0.0], ens.strain])
    pad = lambda a: np.concatenate([[0.0], a])          # noqa: E731 - the unloaded state at ε = 0
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    if len(ens.seeds) > 1:
        ax.fill_between(-eps, -pad(ens.low), -pad(ens.high), color="tab:blue", alpha=0.15, label="range of the seeds")
        for k in range(len(ens.seeds)):
            ax.plot(-eps, -pad(ens.stress_MPa[k]), color="0.55", lw=0.7, label="one seed" if k == 0 else None)
    ax.plot(-eps, -pad(ens.median), "o-" if len(eps) < 30 else "-", color="tab:blue", lw=2.0, ms=3,
            label=f"median of {len(ens.seeds)} seeds" if len(ens.seeds) > 1 else f"seed {ens.seeds[0]}")
    ax.set_xlabel("compressive strain −ε")
    ax.set_ylabel("compressive stress −σ_eng (MPa)")
    if not title:
        title = (f"σ_eng(ε), seed {ens.seeds[0]}" if len(ens.seeds) == 1
                 else f"σ_eng(ε) over seeds {', '.join(map(str, ens.seeds))}")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
