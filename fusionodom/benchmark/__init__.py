"""``fusionodom benchmark``: the paper's Table II over seeds, resumable, scaled out with Ray.

- :mod:`.config`: :class:`BenchmarkConfig` and the ``cpu`` / ``paper`` profiles;
- :mod:`.rows`: the rows (the paper's and the project's) and the paper's numbers;
- :mod:`.graph` / :mod:`.plan`: tasks (simulate, train, evaluate) and their graph;
- :mod:`.store`: the content-addressed, resumable task store;
- :mod:`.executor`: in-process (``--workers 1``) or Ray, the same task functions;
- :mod:`.adopt`: evaluate tasks answered by a finished task that scored their rows;
- :mod:`.tasks`: the task functions;
- :mod:`.aggregate` / :mod:`.report` / :mod:`.figures`: the table (mean ± std over
  seeds), ``results.md`` / ``results.json`` and the figures;
- :mod:`.runner`: :func:`run_benchmark`, all of it in one call.
"""

from fusionodom.benchmark.config import PROFILES, BenchmarkConfig, benchmark_profile
from fusionodom.benchmark.executor import Executor, RunSummary
from fusionodom.benchmark.graph import Task, TaskGraph
from fusionodom.benchmark.plan import plan_benchmark, simulate_task
from fusionodom.benchmark.rows import ROWS, Row
from fusionodom.benchmark.runner import BenchmarkOutcome, run_benchmark
from fusionodom.benchmark.store import TaskStore

__all__ = [
    "PROFILES",
    "ROWS",
    "BenchmarkConfig",
    "BenchmarkOutcome",
    "Executor",
    "Row",
    "RunSummary",
    "Task",
    "TaskGraph",
    "TaskStore",
    "benchmark_profile",
    "plan_benchmark",
    "run_benchmark",
    "simulate_task",
]
