"""Parameter sweeps: many (scenario, strategy, parameters) runs to a table of metrics.

Runs go to local processes, or to a Dask cluster when an address is given
(``pip install -e ".[dask]"``).  Each run is independent and seeded by its
scenario, so a sweep gives the same table wherever it runs.
"""

from __future__ import annotations

import csv
import itertools
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

COLUMNS = ("success", "status", "t_final_s", "min_clearance_m", "final_feature_error_px", "max_control_jump",
           "max_acceleration_jump",
           "rms_delta_ca_m", "rms_delta_ca_only_m", "peak_delta_ca_m", "delta_half_return_s", "back_on_xi0_s",
           "time_on_xi0_s", "manoeuvres", "switch_count",
           "min_linear_velocity", "max_speed", "peak_pan_rate", "max_abs_pan_deg", "heading_range_deg",
           "path_length_m")


def grid(values: dict) -> list[dict]:
    """Every combination of ``{name: [v1, v2, ...]}``."""
    names = list(values)
    return [dict(zip(names, combo)) for combo in itertools.product(*(values[n] for n in names))]


def run_one(scenario: str, strategy: str, params: dict, sampled=None, t_end=None, samples: bool = False):
    """One run of the sweep: the parameters and the metrics of :func:`vnav.metrics.run_metrics`
    (and, with ``samples``, the run's :class:`~vnav.plots.RunSamples` for figures: ``(row, samples)``)."""
    warnings.simplefilter("ignore")
    from .metrics import run_metrics
    from .runner import run
    scene, trace = run(scenario, strategy, params=params, sampled=sampled, t_end=t_end)
    metrics = run_metrics(scene, trace, strategy)
    row = {"scenario": scene.name, "strategy": strategy, "sampled_s": sampled or 0.0, **params}
    row.update({k: metrics[k] for k in COLUMNS})
    if samples:
        from .plots import RunSamples
        return row, RunSamples.of(trace)
    return row


def sweep(scenarios, strategies, values: dict, *, sampled=None, t_end=None, jobs: int = 2, dask: str | None = None,
          progress: bool = True, desc: str = "sweep") -> list[dict]:
    """Run the product of scenarios, strategies and parameter values.

    Parameters
    ----------
    values : dict of name -> list
        Model parameters to vary (any parameter of the vnav models).
    dask : str, optional
        Address of a Dask scheduler (``tcp://host:8786``); local processes otherwise.
    """
    tasks = [(str(s), st, p) for s in scenarios for st in strategies for p in grid(values)]
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(tasks), desc=desc, unit="run")
    if dask:
        try:
            from dask.distributed import Client, as_completed as dask_completed
        except ImportError:
            raise ValueError("--dask needs Dask: pip install -e \".[dask]\"") from None
        client = Client(dask)
        try:
            futures = [client.submit(run_one, s, st, p, sampled, t_end, pure=False) for s, st, p in tasks]
            for _ in dask_completed(futures):
                if bar is not None:
                    bar.update(1)
            rows = client.gather(futures)
        finally:
            client.close()
    else:
        with ProcessPoolExecutor(max_workers=max(1, jobs)) as pool:
            futures = [pool.submit(run_one, s, st, p, sampled, t_end) for s, st, p in tasks]
            for _ in as_completed(futures):
                if bar is not None:
                    bar.update(1)
            rows = [f.result() for f in futures]   # in the order of the grid
    if bar is not None:
        bar.close()
    return rows


def write_csv(rows: list[dict], path) -> None:
    if not rows:
        Path(path).write_text("")
        return
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
