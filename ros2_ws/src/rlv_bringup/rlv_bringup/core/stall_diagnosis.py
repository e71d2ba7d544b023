"""Which node a stalled lockstep graph is waiting for, from the monitor's rows.

In lockstep every node publishes its output stamped t_k once its inputs of step k (or k-1)
are in, so when one node stops publishing the whole graph stops within a step, and each
node's watchdog names only the topics *it* waits for: guidance waits for the plant, the
plant for the torque, the torque for the inner estimate. The first node to time out is
rarely the one at fault. The monitor's rows tell: at the first step that is not complete,
the missing outputs are those of the faulty node and of everything downstream of it within
the step. In `topics.GRAPH_NODES` order every node comes after the nodes whose outputs of
the same step it needs (plant, guidance, observers, then the outer and inner controllers),
so the first node in that order with a missing output on a topic of the data flow (one that
a control node subscribes to) is where the flow stopped.
"""
import numpy as np
from rlv_common import topics

from rlv_bringup.core import timeseries as tsc


def first_missing_output(rows, topic_columns, steps, optional=()):
    """``(step, topic, node)`` of the first missing output of the first incomplete step.

    Parameters
    ----------
    rows : numpy.ndarray
        The monitor's rows (`tsc.STANDARD_COLUMNS`; NaN where a message never came), as far
        as any message came. A step past the last row has nothing: its first output is the
        plant's.
    topic_columns : dict
        Topic -> the column names its message fills.
    steps : int
        Steps of the flight: with every row complete and ``steps`` rows there is no stall.
    optional : iterable of str
        Topics that may legitimately be NaN (diagnostics).

    Returns
    -------
    tuple or None
        None when ``rows`` is empty (nothing is known), the flight is complete, or no
        missing topic maps to a node.
    """
    rows = np.asarray(rows, dtype=float)
    if rows.ndim != 2 or not len(rows):
        return None
    required = {topic: [tsc.STANDARD_COLUMNS.index(name) for name in names]
                for topic, names in topic_columns.items() if topic not in optional}
    missing_at = np.zeros(len(rows), dtype=bool)
    for columns in required.values():
        missing_at |= np.isnan(rows[:, columns]).any(axis=1)
    incomplete = np.flatnonzero(missing_at)
    if not incomplete.size and len(rows) >= steps:
        return None
    step = int(incomplete[0]) if incomplete.size else len(rows)
    row = rows[step] if step < len(rows) else np.full(rows.shape[1], np.nan)
    missing = [topics.TOPIC_INFO[topic] for topic, columns in required.items()
               if topic in topics.TOPIC_INFO and np.isnan(row[columns]).any()]
    # The flow of a step runs through the topics other nodes subscribe to; the plant's truth
    # terms of step k need the torque of step k and come last.
    flow = [info for info in missing if info.subscribers] or missing
    for node in topics.GRAPH_NODES:
        for info in flow:
            if info.publisher == node:
                return step, info.name, node
    return None


def describe(diagnosis, dt):
    """One line for the launcher's error message (``node NAME`` as the launcher names it)."""
    step, topic, node = diagnosis
    return (f'no complete step {step} (t = {step * dt:.2f} s) on the monitor: the first '
            f'missing output in the data flow of the step is {topic} of node {node} (the '
            f'nodes downstream wait for it)')
