from typing import Any, Optional

from . import GridSpec, Params

def sweep(
    client: Any,
    grid: GridSpec,
    params: Optional[Params] = None,
    *,
    chunks: Optional[int] = None,
    threads_per_task: Optional[int] = 1,
    steady_periods: Optional[int] = None,
    force: bool = False,
    model: Optional[str] = None,
    **fixed: float,
) -> Any:
    """The DataFrame of ``vibrobot.sweep(grid, params, **fixed)``, computed on ``client``'s workers."""
