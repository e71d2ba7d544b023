"""The plant's stepping logic, without ROS: lockstep state machine, flow control, real-time
statistics (docs/node-graph.md "Lockstep", "Flow control", "Real time").

Lockstep: the plant owns simulated time. It publishes the state of step k, waits for the
torque stamped t_k, integrates to k+1 and publishes the next state, unless a reader that
acknowledges progress (the monitor's rows, the recorder's written /clock) is more than its
window behind: then the state of step k is held back until that reader catches up. A slow
reader (loaded machine, slow disk) therefore slows the flight instead of losing samples: the
publishers' history (`rlv_common.qos.DATA_DEPTH`) is larger than every window.

`PlantStepper` decides *what* happens; the node does the publishing and integrating.
"""
import math
import time

import numpy as np

MAX_LISTED_STEPS = 200

# Actions returned by `PlantStepper` to the node.
PUBLISH = 'publish'   # publish the state of step k
HOLD = 'hold'         # a reader is behind: publish step k later (on its acknowledgement)
FINISH = 'finish'     # the last step was integrated: the flight is complete


class FlowWindow:
    """Never lead any acknowledging reader by more than its window of steps.

    ``windows``: ``{reader: steps}``. A reader acknowledges with `ack` (the first step it has
    not completed yet); step k may be published while ``k - acked <= window`` for every one.
    """

    def __init__(self, windows):
        for name, window in windows.items():
            if window < 1:
                raise ValueError(f'flow-control window of {name} must be >= 1, got {window}')
        self.windows = dict(windows)
        self.acked = {name: 0 for name in windows}

    def ack(self, reader, step):
        """Record ``reader``'s progress; True when it advanced."""
        if step > self.acked[reader]:
            self.acked[reader] = step
            return True
        return False

    def behind(self, k):
        """Readers more than their window behind step ``k`` (empty: k may be published)."""
        return [name for name, window in self.windows.items() if k - self.acked[name] > window]


class PlantStepper:
    """Lockstep state machine of the plant: step index, start, hold-back and end."""

    def __init__(self, steps, flow=None):
        if steps < 1:
            raise ValueError(f'a flight needs at least one step, got {steps}')
        self.steps = steps
        self.flow = flow or FlowWindow({})
        self.k = 0
        self.started = False
        self.blocked = False
        self.done = False

    def start(self):
        """Step 0 may run: returns `PUBLISH` (the state of step 0)."""
        self.started = True
        return PUBLISH

    def accepts(self, step):
        """True when a torque stamped ``step`` is the one step k waits for."""
        return self.started and not self.done and step == self.k

    def advance(self):
        """Step k was integrated: move to k+1; returns `FINISH`, `PUBLISH` or `HOLD`."""
        self.k += 1
        if self.k >= self.steps:
            self.done = True
            return FINISH
        if self.flow.behind(self.k):
            self.blocked = True
            return HOLD
        return PUBLISH

    def on_ack(self, reader, step):
        """A reader's progress; returns `PUBLISH` when it releases a held step, else None.

        The second value says whether the reader advanced (a sign of life for the watchdog).
        """
        advanced = self.flow.ack(reader, step)
        if self.blocked and not self.done and not self.flow.behind(self.k):
            self.blocked = False
            return PUBLISH, advanced
        return None, advanced

    def waiting_for(self):
        """Readers the held step waits for (empty when not blocked)."""
        return self.flow.behind(self.k) if self.blocked else []


def percentile(values, q):
    """``q``-th percentile (0..100) of a non-empty sequence, None for an empty one."""
    return float(np.percentile(values, q)) if len(values) else None


def _round(value):
    return None if value is None or not math.isfinite(value) else round(value, 4)


class RealTimeStats:
    """Wall-clock bookkeeping of the real-time mode (state-to-torque latency, deadlines)."""

    def __init__(self, dt, clock=time.perf_counter):
        self.dt = dt
        self.clock = clock
        self._last_tick = None
        self.n = 0
        self._publish_time = {}
        self.latencies = []
        self.missed = []
        self.late = []
        self.lateness = []
        self._t0 = None

    def start(self):
        self._t0 = self.clock()

    def state_published(self, step):
        self._publish_time[step] = self.clock()

    def torque_received(self, step):
        sent = self._publish_time.pop(step, None)
        if sent is not None:
            self.latencies.append(self.clock() - sent)

    def tick(self, step, held_step):
        """Tick integrating ``step`` with the torque of ``held_step``.

        Late: more than 1.5 dt after the previous tick (a period was lost). Drift: behind
        the ideal schedule t0 + (step + 1) dt (rcl timers skip lost periods, never catch up).
        """
        now = self.clock()
        self.lateness.append(now - (self._t0 + (step + 1) * self.dt))
        if self._last_tick is not None and now - self._last_tick > 1.5 * self.dt:
            self.late.append(step)
        self._last_tick = now
        if held_step != step:
            self.missed.append(step)
        self.n += 1

    def report(self):
        ms = [1e3 * value for value in self.latencies]
        lateness_ms = [1e3 * value for value in self.lateness]
        return {
            'steps': self.n, 'dt_s': self.dt,
            'latency': {'samples': len(ms), 'median_ms': _round(percentile(ms, 50)),
                        'p99_ms': _round(percentile(ms, 99)),
                        'max_ms': _round(max(ms) if ms else None)},
            'drift_behind_schedule_ms': {
                'median': _round(percentile(lateness_ms, 50)),
                'p99': _round(percentile(lateness_ms, 99)),
                'final': _round(lateness_ms[-1] if lateness_ms else None)},
            'late_rule': 'tick more than 1.5 dt after the previous one',
            'missed_rule': 'torque of step k not received before the tick integrating k',
            'missed_count': len(self.missed), 'missed_steps': self.missed[:MAX_LISTED_STEPS],
            'late_count': len(self.late), 'late_steps': self.late[:MAX_LISTED_STEPS],
        }
