"""The columns of a time series as one summary reads them: each computed once.

A summary reads the same columns many times (the estimates and the truth of each loop in
every window, the torque in several blocks); `SeriesColumns` gathers each column, each stack
of columns and each "has data" answer once and hands out the same read-only arrays, so a
block that would modify one in place raises instead of changing what the next block reads.
"""
import numpy as np


def _read_only(array):
    array.flags.writeable = False
    return array


class SeriesColumns:
    """A read-only, memoised view of a `rlv_bringup.core.timeseries.TimeSeries` (the subset
    of its interface the summary uses: ``in``, ``len``, `column`, `columns_array`,
    `has_data`). The series must not grow while the view is in use."""

    def __init__(self, series):
        self._series = series
        self._columns = {}
        self._stacks = {}
        self._has_data = {}

    def __contains__(self, name):
        return name in self._series

    def __len__(self):
        return len(self._series)

    def column(self, name):
        """The column as a read-only float64 array, shape (len(self),)."""
        if name not in self._columns:
            self._columns[name] = _read_only(self._series.column(name))
        return self._columns[name]

    __getitem__ = column

    def columns_array(self, names):
        """Several columns stacked, read-only, shape (len(self), len(names))."""
        key = tuple(names)
        if key not in self._stacks:
            self._stacks[key] = _read_only(self._series.columns_array(key))
        return self._stacks[key]

    def has_data(self, name):
        """True when the column exists and holds at least one non-NaN value."""
        if name not in self._has_data:
            self._has_data[name] = (name in self._series
                                    and bool(np.any(np.isfinite(self.column(name)))))
        return self._has_data[name]
