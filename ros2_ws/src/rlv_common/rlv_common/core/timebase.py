"""Simulated time base: step index k <-> integer nanoseconds, never accumulated floats."""

NS_PER_S = 1_000_000_000


def dt_to_ns(dt):
    """Step size [s] as integer nanoseconds; rejects steps that are not a whole ns."""
    dt_ns = round(dt * NS_PER_S)
    if dt_ns <= 0 or abs(dt_ns - dt * NS_PER_S) > 1e-3:
        raise ValueError(f'dt = {dt!r} s must be a positive whole number of nanoseconds')
    return dt_ns


def step_to_ns(step, dt_ns):
    """Stamp of step k [ns]."""
    return int(step) * int(dt_ns)


def ns_to_step(stamp_ns, dt_ns):
    """Step index of a stamp; raises if the stamp is not on the step grid."""
    step, remainder = divmod(int(stamp_ns), int(dt_ns))
    if remainder:
        raise ValueError(f'stamp {stamp_ns} ns is not a multiple of the step {dt_ns} ns')
    return step


def step_to_seconds(step, dt_ns):
    """Simulated time of step k [s] (for reports; computed from the integer stamp)."""
    return step_to_ns(step, dt_ns) / NS_PER_S
