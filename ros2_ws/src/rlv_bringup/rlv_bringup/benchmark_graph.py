"""``scripts/benchmark_graph.sh``: speed of the lockstep node graph against this machine's floor.

In one run it measures, as steps per second and real-time factor (simulated s per wall s):

1. the node graph: the flight in lockstep with separate processes (plant, guidance, two
   observers, two controllers, monitor: what ``run_sim.sh --no-record`` starts), timed from
   the first complete row to the last (start-up excluded);
2. the floor: a ring of as many processes passing an empty Vector3Stamped per step
   (`rlv_bringup.ring_benchmark`), the fastest any lockstep graph of that many processes can
   step here;
3. the composed mode: the same node classes in one process (EventsExecutor), and the
   in-process ring of as many nodes, its floor;
4. optional variants of the graph (``--variant NAME='LAUNCHER ARGS'``, e.g.
   ``--variant "clock-every-step=--clock-decimation 1"``) to measure one lever at a time.

The machine is shared and its speed drifts: with ``--repeat N`` the cases run N rounds,
alternating within each round (graph, ring, variants, ...), and the report gives the median
of each case and the median of the per-round ratios graph / ring (each ratio from runs a
few seconds apart).

Usage::

    scripts/benchmark_graph.sh [--duration S] [--ring-steps N] [--repeat N]
        [--variant NAME=ARGS ...] [--json FILE] [--skip-composed]

The ratio graph / ring is reported, not enforced (target: >= 70 %).
"""
import argparse
import json
import os
import shlex
import statistics
import subprocess
import sys
import tempfile

from rlv_bringup import ring_benchmark
from rlv_bringup.launcher import node_specs

GRAPH_PROCESSES = len(node_specs('seso', 'lockstep'))  # the control graph and the monitor


def run_graph(duration, composed, run_dir, extra=()):
    """Run the launcher; returns its summary's ``node_graph`` block (raises on failure)."""
    summary_path = os.path.join(run_dir, 'summary.json')
    argv = [sys.executable, '-m', 'rlv_bringup.launcher', '--duration', str(duration),
            '--no-record', '--run-dir', run_dir, '--summary', summary_path, '--quiet',
            *extra]
    if composed:
        argv.append('--composed')
    proc = subprocess.run(argv, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f'graph run failed (exit {proc.returncode}): {proc.stderr[-2000:]}')
    with open(summary_path, encoding='utf-8') as stream:
        summary = json.load(stream)
    block = summary['node_graph']
    block['wall_time_s'] = summary['wall_time_s']
    block['real_time_factor'] = summary['real_time_factor']
    return block


def parse_variant(text):
    """``NAME=ARGS`` -> ``(name, [args])``; raises ValueError naming the bad text."""
    name, sep, args = text.partition('=')
    if not sep or not name.strip():
        raise ValueError(f'--variant must be NAME=LAUNCHER_ARGS, got {text!r}')
    return name.strip(), shlex.split(args)


def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--duration', type=float, default=500.0, help='simulated s')
    parser.add_argument('--ring-steps', type=int, default=None,
                        help='ring cycles (default: as many as the flight has steps, <= 20000)')
    parser.add_argument('--repeat', type=int, default=1, help='alternating rounds')
    parser.add_argument('--variant', action='append', default=[], metavar='NAME=ARGS',
                        help='also run the graph with these launcher arguments')
    parser.add_argument('--skip-composed', action='store_true')
    parser.add_argument('--json', default=None, help='write the figures here')
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error(f'--repeat must be >= 1, got {args.repeat}')
    try:
        args.variants = [parse_variant(text) for text in args.variant]
    except ValueError as err:
        parser.error(str(err))
    return args


def _case_summary(runs):
    rates = [run['steps_per_s'] for run in runs]
    return {'runs': runs, 'steps_per_s': statistics.median(rates),
            'real_time_factor': statistics.median(run['real_time_factor'] for run in runs),
            'steps_per_s_all': rates}


def run_rounds(args, tmp):
    """Every case once per round, alternating; returns ``{case: [result, ...]}``."""
    steps = int(round(args.duration / 0.01))
    ring_steps = args.ring_steps or max(min(steps, 20000), 1000)
    cases = {'graph': [], 'ring': []}
    cases.update({name: [] for name, _ in args.variants})
    if not args.skip_composed:
        cases.update({'composed': [], 'ring_in_process': []})
    for round_index in range(args.repeat):
        def run_dir(name):
            return os.path.join(tmp, f'{name}-{round_index}')
        cases['graph'].append(run_graph(args.duration, False, run_dir('graph')))
        cases['ring'].append(ring_benchmark.benchmark(GRAPH_PROCESSES, ring_steps))
        for name, extra in args.variants:
            cases[name].append(run_graph(args.duration, False, run_dir(name), extra))
        if not args.skip_composed:
            cases['composed'].append(run_graph(args.duration, True, run_dir('composed')))
            cases['ring_in_process'].append(ring_benchmark.benchmark(
                GRAPH_PROCESSES, ring_steps, composed=True))
        print(f'round {round_index + 1}/{args.repeat}: ' + ', '.join(
            f'{name} {runs[-1]["steps_per_s"]:.0f}' for name, runs in cases.items()),
            file=sys.stderr, flush=True)
    return cases


def main(argv=None):
    args = parse_args(argv)
    with tempfile.TemporaryDirectory(prefix='rlv-bench-') as tmp:
        cases = run_rounds(args, tmp)
    results = {'duration_s': args.duration, 'repeat': args.repeat,
               'variants': {name: extra for name, extra in args.variants}}
    results.update({name: _case_summary(runs) for name, runs in cases.items()})
    ratios = [graph['steps_per_s'] / ring['steps_per_s']
              for graph, ring in zip(cases['graph'], cases['ring'])]
    results['graph_over_ring'] = statistics.median(ratios)
    results['graph_over_ring_all'] = ratios
    for name, _ in args.variants:
        results[f'{name}_over_ring'] = statistics.median(
            run['steps_per_s'] / ring['steps_per_s'] for run, ring in zip(cases[name],
                                                                          cases['ring']))
    if 'composed' in results:
        results['composed_over_ring_in_process'] = statistics.median(
            run['steps_per_s'] / ring['steps_per_s'] for run, ring in zip(
                cases['composed'], cases['ring_in_process']))
    report(results, args)
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as stream:
            json.dump(results, stream, indent=2)
    return 0


def report(results, args):
    median = ' (medians of %d rounds)' % args.repeat if args.repeat > 1 else ''
    graph, ring = results['graph'], results['ring']
    print(f'graph ({GRAPH_PROCESSES} processes, lockstep): {graph["steps_per_s"]:.0f} steps/s, '
          f'real-time factor {graph["real_time_factor"]:.2f}{median}')
    print(f'ring of {GRAPH_PROCESSES} processes (floor): {ring["steps_per_s"]:.0f} steps/s, '
          f'real-time factor {ring["real_time_factor"]:.2f}')
    print(f'graph / ring: {100 * results["graph_over_ring"]:.0f} % (target >= 70 %)')
    for name, extra in args.variants:
        print(f'variant {name} ({" ".join(extra)}): {results[name]["steps_per_s"]:.0f} '
              f'steps/s, {100 * results[name + "_over_ring"]:.0f} % of the ring')
    if 'composed' in results:
        print(f'composed (1 process): {results["composed"]["steps_per_s"]:.0f} steps/s, '
              f'real-time factor {results["composed"]["real_time_factor"]:.2f}')
        print(f'in-process ring of {GRAPH_PROCESSES} nodes: '
              f'{results["ring_in_process"]["steps_per_s"]:.0f} steps/s')


if __name__ == '__main__':
    sys.exit(main())
