"""Progress bars for the commands that run many episodes (``findpath eval``, ``expert-map``,
``demos``): one helper, so every command shows the same bar and can switch it off.

    with episode_progress(total=500, description="eval expert", enabled=True) as advance:
        ...
        advance(n_finished_this_step)

The bar is tqdm's, written to stderr (stdout stays clean for ``--json``). The first update can
take seconds on a fresh install: the numba kernels compile on first use; the bar's description
says so until the first episode finishes.
"""

from __future__ import annotations

import contextlib
import sys
from typing import Callable, Iterator

FIRST_USE_NOTE = " (starting: a first run compiles the kernels)"
#: seconds before the bar appears
SHOW_AFTER = 0.5


@contextlib.contextmanager
def episode_progress(total: int, description: str, enabled: bool = True
                     ) -> Iterator[Callable[[int], None]]:
    """Yield ``advance(n)``, which moves a bar of ``total`` episodes on by ``n``; a no-op when
    ``enabled`` is false."""
    if not enabled:
        yield lambda n: None
        return
    from tqdm import tqdm

    # shown after SHOW_AFTER seconds only: a run that fails on bad input at once prints its
    # one-line error and no bar
    with tqdm(total=int(total), desc=description + FIRST_USE_NOTE, unit="episode",
              file=sys.stderr, dynamic_ncols=True, leave=False, delay=SHOW_AFTER) as bar:
        def advance(n: int) -> None:
            if n:
                if bar.n == 0:
                    bar.set_description(description, refresh=False)
                bar.update(int(n))
                if bar.n >= bar.total:  # tqdm skips updates within mininterval: show the end
                    bar.refresh()
        yield advance
