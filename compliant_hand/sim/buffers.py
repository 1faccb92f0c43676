"""GrowingArray: a preallocated array that grows along its first axis (the recorders' buffers)."""

from __future__ import annotations

import numpy as np


class GrowingArray:
    """Rows written in place into a preallocated array, doubled when full.

    ``room(k)`` returns the buffer with space for ``k`` more rows after the ``n`` filled
    ones (the caller writes them and advances ``n``); :meth:`view` is the filled part.
    """

    def __init__(self, shape: tuple, capacity: int = 256, dtype=float):
        self.data = np.zeros((max(1, capacity), *shape), dtype=dtype)
        self.n = 0

    def room(self, extra: int = 1) -> np.ndarray:
        """The buffer, with room for ``extra`` more rows after ``n`` (new rows are zeros)."""
        if self.n + extra > len(self.data):
            grown = np.zeros((max(2 * len(self.data), self.n + extra), *self.data.shape[1:]), self.data.dtype)
            grown[: self.n] = self.data[: self.n]
            self.data = grown
        return self.data

    def view(self) -> np.ndarray:
        """The filled rows (a view)."""
        return self.data[: self.n]
