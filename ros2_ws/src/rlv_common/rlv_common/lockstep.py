"""Stamp synchroniser and progress watchdog for the node graph (no rclpy inside).

Lockstep (docs/node-graph.md): a reactive node collects, per step index k, one value from
each of its input topics (each stamped t_k = k dt) and runs its core exactly once per step,
in step order, when the set for step k is complete. Values of later steps that arrive early
are held; duplicates and values of steps already processed are dropped and counted.

Real time: the node runs on the arrival of its *trigger* inputs (those that must belong to
the same step, e.g. the plant state) and uses the latest value of every other input (a
zero-order hold), which is what a flight computer does with asynchronous data.

The watchdog turns "no progress" into an error that names what is missing, never a hang.
"""
import time

LOCKSTEP = 'lockstep'
REALTIME = 'realtime'
MODES = (LOCKSTEP, REALTIME)


class LockstepFault(RuntimeError):
    """The graph stopped making progress or delivered an invalid value; names the cause."""


def check_mode(mode):
    """Return ``mode`` if it is 'lockstep' or 'realtime', else raise ValueError naming it."""
    if mode not in MODES:
        raise ValueError(f'parameter mode must be one of {MODES}, got {mode!r}')
    return mode


class StepSynchronizer:
    """Collect one value per input slot and step; call ``on_step(step, values)`` in order.

    Parameters
    ----------
    slot_names : sequence of str
        One name per input (the topic names), used in `missing`.
    on_step : callable
        ``on_step(step, values)`` with ``values`` a list in slot order. In lockstep it is
        called once per step, for consecutive steps from `first_step`.
    mode : {'lockstep', 'realtime'}
    trigger_slots : sequence of int, optional
        Real time only: slots that must carry the same step to fire (default: all).
    first_step : int
        The first step expected in lockstep.
    max_pending : int
        Lockstep: the most future steps held before `LockstepFault` (a runaway input).
    """

    def __init__(self, slot_names, on_step, *, mode=LOCKSTEP, trigger_slots=None,
                 first_step=0, max_pending=1000):
        self.slot_names = tuple(slot_names)
        if not self.slot_names:
            raise ValueError('a synchroniser needs at least one input slot')
        self._on_step = on_step
        self._mode = check_mode(mode)
        self._n = len(self.slot_names)
        self._pending = {}
        self.next_step = int(first_step)
        self._max_pending = int(max_pending)
        self._trigger = tuple(range(self._n) if trigger_slots is None else trigger_slots)
        self._latest = [None] * self._n
        self._latest_step = [-1] * self._n
        self.dropped = 0
        self.completed = 0

    def put(self, slot, step, value):
        """Store ``value`` of input ``slot`` for ``step``; may call ``on_step``."""
        if self._mode == LOCKSTEP:
            self._put_lockstep(slot, step, value)
        else:
            self._put_realtime(slot, step, value)

    def _put_lockstep(self, slot, step, value):
        if step < self.next_step:
            self.dropped += 1
            return
        values = self._pending.get(step)
        if values is None:
            if len(self._pending) >= self._max_pending:
                raise LockstepFault(
                    f'{len(self._pending)} steps pending while waiting for step '
                    f'{self.next_step}: missing {self.missing()}')
            values = self._pending[step] = [None] * self._n
        if values[slot] is not None:
            self.dropped += 1
            return
        values[slot] = value
        self._drain()

    def _drain(self):
        pending = self._pending
        while True:
            values = pending.get(self.next_step)
            if values is None or None in values:
                return
            del pending[self.next_step]
            step = self.next_step
            self.next_step += 1
            self.completed += 1
            self._on_step(step, values)

    def _put_realtime(self, slot, step, value):
        if step < self._latest_step[slot]:
            self.dropped += 1
            return
        self._latest[slot] = value
        self._latest_step[slot] = step
        if slot not in self._trigger or step < self.next_step:
            return
        for index in self._trigger:
            if self._latest_step[index] != step:
                return
        if None in self._latest:
            return
        self.next_step = step + 1
        self.completed += 1
        self._on_step(step, list(self._latest))

    def missing(self, step=None):
        """Names of the slots without a value for ``step`` (default: the next step)."""
        step = self.next_step if step is None else step
        if self._mode == REALTIME:
            return [name for name, value in zip(self.slot_names, self._latest) if value is None]
        values = self._pending.get(step)
        if values is None:
            return list(self.slot_names)
        return [name for name, value in zip(self.slot_names, values) if value is None]


class Watchdog:
    """Wall-clock progress watchdog: `expired` once no `kick` came for `timeout` seconds.

    Parameters
    ----------
    timeout : float
        Seconds of no progress after which the run is declared stalled (> 0).
    clock : callable, optional
        Monotonic time source in seconds (tests inject one).
    """

    def __init__(self, timeout, clock=time.monotonic):
        if not timeout > 0.0:
            raise ValueError(f'watchdog timeout must be > 0 s, got {timeout!r}')
        self.timeout = float(timeout)
        self._clock = clock
        self._last = clock()

    def kick(self):
        """Record progress now."""
        self._last = self._clock()

    def idle_time(self):
        """Seconds since the last `kick`."""
        return self._clock() - self._last

    def expired(self):
        """True when no progress came for longer than the timeout."""
        return self.idle_time() > self.timeout
