"""motorlink.study: design studies at scale (parameter maps and uncertainty) on Dask, with
results as xarray Datasets stored in Zarr (docs/studies.md).

* :mod:`.spec` — the study file: base design, grid and random samples, quantities, options;
  every problem named at once.
* :mod:`.quantities` — the per-design quantities (the documented vocabulary), the one
  adapter to the model and the engines.
* :mod:`.runner` — Dask batches, worker plugin, Zarr store with resume, progress.
* :mod:`.accessor` — ``Dataset.study`` helpers (figures, failures, summary).

``run(study, client=None) -> xarray.Dataset`` is the Python entry point.
"""
from .quantities import DEFAULT_QUANTITIES, QUANTITIES, QuantityOptions, evaluate_design
from .runner import STATUS, StudyWorkerPlugin, evaluate_point, open_results, results_path, run, to_netcdf
from .spec import GridAxis, SampledField, Study, load_study, study_from_dict
from . import accessor as _accessor  # noqa: F401  (registers Dataset.study)

__all__ = [
    "run",
    "load_study",
    "study_from_dict",
    "Study",
    "GridAxis",
    "SampledField",
    "QuantityOptions",
    "QUANTITIES",
    "DEFAULT_QUANTITIES",
    "evaluate_design",
    "evaluate_point",
    "open_results",
    "results_path",
    "to_netcdf",
    "STATUS",
    "StudyWorkerPlugin",
]
