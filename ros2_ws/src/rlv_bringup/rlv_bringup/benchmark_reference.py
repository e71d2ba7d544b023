"""Speed of the in-process reference loop (``scripts/benchmark_reference.sh``); not a test.

Runs the flight (default: scenario ``proposed``, paper gains, 500 s) pinned to one CPU core,
twice:

1. as ``run_reference.sh`` runs it (every step recorded into the `TimeSeries`, no part
   timing): the real-time factor RTF = simulated time / wall time;
2. with every part of the step timed by ``time.perf_counter`` (plant = outputs + truth
   lumped terms + RK4 step, guidance = command + update, observers = estimates + updates,
   controllers = outer + inner step, recording = building the row): the cost split.

The target is RTF >= 200 (`TARGET_RTF`: 500 s in 2.5 s); the split says which part limits it.
"""
import argparse
import json
import os
import sys
import time

from rlv_bringup.core import closed_loop
from rlv_bringup.core import scenarios

TARGET_RTF = 200.0


def _pin_to_one_core(cpu):
    """Pin this process to one core (the target is "on one core"); returns the core used."""
    if not hasattr(os, 'sched_setaffinity'):
        return None
    allowed = sorted(os.sched_getaffinity(0))
    core = allowed[0] if cpu is None else int(cpu)
    if core not in allowed:
        raise SystemExit(f'benchmark_reference: cpu {core} not available (allowed {allowed})')
    os.sched_setaffinity(0, {core})
    return core


def run_once(spec, profile):
    """Build and run the loop once; returns (build_s, RunResult)."""
    start = time.perf_counter()
    loop = closed_loop.ClosedLoop(spec)
    build = time.perf_counter() - start
    return build, loop.run(profile=profile)


def split_table(result):
    """Rows (part, seconds, us per step, share of the profiled loop time)."""
    steps = max(result.steps, 1)
    total = result.wall_time_s
    rows = []
    accounted = 0.0
    for part in closed_loop.PARTS:
        seconds = result.part_times_s[part]
        accounted += seconds
        rows.append((part, seconds, 1e6 * seconds / steps, seconds / total if total else 0.0))
    rest = max(total - accounted, 0.0)
    rows.append(('loop overhead', rest, 1e6 * rest / steps, rest / total if total else 0.0))
    return rows


def main(argv=None):
    """Entry point; prints the RTF and the split, optionally writes them as JSON."""
    parser = argparse.ArgumentParser(prog='benchmark_reference.sh', description=__doc__.split(
        '\n')[0])
    parser.add_argument('--scenario', default=scenarios.DEFAULT_SCENARIO)
    parser.add_argument('--gains', default=None)
    parser.add_argument('--params', default=None)
    parser.add_argument('--duration', type=float, default=scenarios.DEFAULT_DURATION_S)
    parser.add_argument('--cpu', type=int, default=None, help='core to pin to')
    parser.add_argument('--json', default=None, help='also write the figures to this file')
    args = parser.parse_args(argv)
    core = _pin_to_one_core(args.cpu)
    spec = scenarios.resolve(args.scenario, args.gains, params_path=args.params,
                             duration_s=args.duration)
    build, plain = run_once(spec, profile=False)
    rtf = spec.steps * spec.dt / plain.wall_time_s
    print(f'reference loop: scenario {spec.scenario} ({spec.observer} + {spec.law}), gains '
          f'{spec.gains}, {spec.duration_s:g} s = {spec.steps} steps, pinned to cpu {core}')
    print(f'  build {build:.3f} s; run {plain.wall_time_s:.3f} s; status {plain.status}')
    print(f'  real-time factor {rtf:.1f}x (target {TARGET_RTF:g}x: '
          f'{"met" if rtf >= TARGET_RTF else "NOT met"}); '
          f'{1e6 * plain.wall_time_s / max(plain.steps, 1):.1f} us per step')
    _, profiled = run_once(spec, profile=True)
    print(f'  cost split (profiled run, {profiled.wall_time_s:.3f} s incl. timer overhead):')
    rows = split_table(profiled)
    for part, seconds, per_step, share in rows:
        print(f'    {part:<14} {seconds:8.3f} s  {per_step:8.1f} us/step  {100 * share:5.1f} %')
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as stream:
            json.dump({
                'scenario': spec.as_dict(), 'cpu': core, 'steps': plain.steps,
                'build_s': build, 'wall_time_s': plain.wall_time_s, 'real_time_factor': rtf,
                'target_real_time_factor': TARGET_RTF, 'status': plain.status,
                'profiled_wall_time_s': profiled.wall_time_s,
                'split': [{'part': p, 'seconds': s, 'us_per_step': u, 'share': f}
                          for p, s, u, f in rows],
            }, stream, indent=2)
            stream.write('\n')
    return 0 if plain.ok else 1


if __name__ == '__main__':
    sys.exit(main())
