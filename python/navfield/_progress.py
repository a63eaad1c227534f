"""The progress bar behind ``progress=True``: tqdm, when it is installed."""

from __future__ import annotations


class Bar:
    """Called as ``bar(done, total)`` by a long call; closed when the call returns."""

    def __init__(self, what: str) -> None:
        try:
            from tqdm.auto import tqdm
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ValueError("progress=True draws a tqdm bar: pip install tqdm") from e
        self._tqdm = tqdm
        self._what = what
        self._bar = None

    def __call__(self, done: int, total: int) -> None:
        if self._bar is None:
            self._bar = self._tqdm(total=total, desc=self._what)
        self._bar.n = done
        self._bar.refresh()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
