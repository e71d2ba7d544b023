"""``scripts/benchmark_graph.sh``: speed of the lockstep node graph against this machine's floor.

In one run it measures, as steps per second and real-time factor (simulated s per wall s):

1. the node graph: the flight in lockstep with separate processes (plant, guidance, two
   observers, two controllers, monitor: what ``run_sim.sh --no-record`` starts), timed from
   the first complete row to the last (start-up excluded);
2. the floor: a ring of as many processes passing an empty Vector3Stamped per step
   (`rlv_bringup.ring_benchmark`), the fastest any lockstep graph of that many processes can
   step here;
3. the composed mode: the same node classes in one process (EventsExecutor), and the
   in-process ring of as many nodes, its floor.

Usage::

    scripts/benchmark_graph.sh [--duration S] [--ring-steps N] [--json FILE] [--skip-composed]

The ratio graph / ring is reported, not enforced (issue #4 target: >= 70 %).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

from rlv_bringup import ring_benchmark


def run_graph(duration, composed, run_dir):
    """Run the launcher; returns its summary's ``node_graph`` block (raises on failure)."""
    summary_path = os.path.join(run_dir, 'summary.json')
    argv = [sys.executable, '-m', 'rlv_bringup.launcher', '--duration', str(duration),
            '--no-record', '--run-dir', run_dir, '--summary', summary_path, '--quiet']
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


def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--duration', type=float, default=500.0, help='simulated s')
    parser.add_argument('--ring-steps', type=int, default=None,
                        help='ring cycles (default: as many as the flight has steps, <= 20000)')
    parser.add_argument('--skip-composed', action='store_true')
    parser.add_argument('--json', default=None, help='write the figures here')
    return parser.parse_args(argv)


def main(argv=None):
    args = parse_args(argv)
    steps = int(round(args.duration / 0.01))
    ring_steps = args.ring_steps or max(min(steps, 20000), 1000)
    results = {'duration_s': args.duration}
    with tempfile.TemporaryDirectory(prefix='rlv-bench-') as tmp:
        graph = run_graph(args.duration, False, os.path.join(tmp, 'graph'))
        processes = graph['processes']
        results['graph'] = graph
        results['ring'] = ring_benchmark.benchmark(processes, ring_steps, composed=False)
        if not args.skip_composed:
            results['composed'] = run_graph(args.duration, True, os.path.join(tmp, 'composed'))
            results['ring_in_process'] = ring_benchmark.benchmark(processes, ring_steps,
                                                                  composed=True)
    results['graph_over_ring'] = results['graph']['steps_per_s'] / results['ring'][
        'steps_per_s']
    if 'composed' in results:
        results['composed_over_ring_in_process'] = results['composed']['steps_per_s'] / \
            results['ring_in_process']['steps_per_s']
    print(f"graph ({processes} processes, lockstep): {results['graph']['steps_per_s']:.0f} "
          f"steps/s, real-time factor {results['graph']['real_time_factor']:.2f}")
    ring = results['ring']
    print(f"ring of {processes} processes (floor): {ring['steps_per_s']:.0f} steps/s, "
          f"real-time factor {ring['real_time_factor']:.2f}")
    print(f"graph / ring: {100 * results['graph_over_ring']:.0f} % (target >= 70 %)")
    if 'composed' in results:
        print(f"composed (1 process): {results['composed']['steps_per_s']:.0f} steps/s, "
              f"real-time factor {results['composed']['real_time_factor']:.2f}")
        print(f"in-process ring of {processes} nodes: "
              f"{results['ring_in_process']['steps_per_s']:.0f} steps/s")
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as stream:
            json.dump(results, stream, indent=2)
    return 0


if __name__ == '__main__':
    sys.exit(main())
