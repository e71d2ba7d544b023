"""Campaign throughput (``scripts/benchmark_campaign.sh``): flights/s, scaling, overhead.

Usage::

    scripts/benchmark_campaign.sh [--flights N] [--duration S] [--short-flights N]
        [--max-workers W] [--repeats R] [--json FILE]

Measured, on a loopback LocalCluster of 1 .. W single-threaded worker processes (each
started and warmed by one flight before timing, so imports are not in the rates):

* in-process cost of `rlv_campaign.flight.fly` for a ``--duration`` flight and for a one-step
  flight (the per-flight set-up: parameter resolution, building the plant tables);
* per worker count (the fastest of ``--repeats`` batches): flights/s on ``--flights``
  dispersed flights of ``--duration`` seconds, scaling efficiency ``rate(W) / (W rate(1))``,
  and the wall time of one-step flights per task and worker (the overhead per task: set-up +
  Dask scheduling + result transfer);
* the cluster start-up time;
* the projected wall time of 1000 flights of 500 s on the largest worker count: start-up +
  1000 (overhead + 50000 steps x step cost) / (W x efficiency), the step cost from the
  in-process ``--duration`` flight.

Benchmarks report; nothing here asserts a wall-clock figure.
"""
import argparse
import json
import logging
import os
import statistics
import sys
import time

from distributed import Client, LocalCluster, wait

from rlv_campaign import cases, dispersions, flight
from rlv_campaign import spec as spec_mod

PROJECTED_FLIGHTS = 1000
PROJECTED_DURATION_S = 500.0
ONE_STEP_S = 0.01


def _document(spec, run):
    _, values = dispersions.draw_run(spec, run)
    return cases.apply_dispersions(spec.base_document, spec.dispersions, values)


def _median_fly(document, duration, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        flight.fly(document, 'proposed', duration)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _timed_batch(client, documents, duration):
    start = time.perf_counter()
    futures = [client.submit(_fly_status, doc, duration, pure=False) for doc in documents]
    wait(futures)
    wall = time.perf_counter() - start
    statuses = [f.result() for f in futures]
    return wall, statuses


def _fly_status(document, duration):
    return flight.fly(document, 'proposed', duration).status


def measure(spec, flights, duration, short_flights, max_workers, repeats=2):
    """All figures of the module docstring as a dict."""
    documents = [_document(spec, run) for run in range(max(flights, short_flights))]
    out = {'flight_duration_s': duration, 'flights': flights, 'short_flights': short_flights,
           'load_average_start': os.getloadavg(), 'cpu_count': os.cpu_count()}
    _median_fly(documents[0], ONE_STEP_S, 1)                     # imports, caches
    out['in_process_setup_s'] = _median_fly(documents[0], ONE_STEP_S, 3)
    out['in_process_flight_s'] = _median_fly(documents[0], duration, 3)
    out['repeats'] = repeats
    steps = int(round(duration / ONE_STEP_S))
    out['step_cost_s'] = max(out['in_process_flight_s'] - out['in_process_setup_s'], 0.0) / steps
    per_workers = {}
    for workers in range(1, max_workers + 1):
        start = time.perf_counter()
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               host='127.0.0.1', dashboard_address=None,
                               silence_logs=logging.ERROR)
        client = Client(cluster)
        _timed_batch(client, documents[:workers], ONE_STEP_S)      # warm every worker
        startup = time.perf_counter() - start
        # The best of `repeats` batches: on a shared machine the load only ever adds time.
        short_wall = min(_timed_batch(client, documents[:short_flights], ONE_STEP_S)[0]
                         for _ in range(repeats))
        batches = [_timed_batch(client, documents[:flights], duration) for _ in range(repeats)]
        long_wall, statuses = min(batches, key=lambda batch: batch[0])
        client.close()
        cluster.close()
        per_workers[workers] = {
            'startup_s': startup,
            'overhead_per_task_s': short_wall * workers / short_flights,
            'flights_per_s': flights / long_wall,
            'sim_seconds_per_s': flights * duration / long_wall,
            'wall_s': long_wall,
            'statuses': {s: statuses.count(s) for s in set(statuses)},
        }
    base = per_workers[1]['flights_per_s']
    for workers, figures in per_workers.items():
        figures['scaling_efficiency'] = figures['flights_per_s'] / (workers * base)
    out['workers'] = per_workers
    top = per_workers[max_workers]
    steps_500 = PROJECTED_DURATION_S / ONE_STEP_S
    per_flight = top['overhead_per_task_s'] + steps_500 * out['step_cost_s']
    out['projected_1000x500s_wall_s'] = (top['startup_s'] + PROJECTED_FLIGHTS * per_flight
                                         / (max_workers * top['scaling_efficiency']))
    out['load_average_end'] = os.getloadavg()
    return out


def print_report(figures, stream=sys.stdout):
    """Human-readable lines of `measure`'s figures."""
    print(f"load average at start {figures['load_average_start'][0]:.2f}, end "
          f"{figures['load_average_end'][0]:.2f} ({figures['cpu_count']} cores)", file=stream)
    print(f"in-process: set-up {figures['in_process_setup_s'] * 1e3:.0f} ms per flight, "
          f"{figures['flight_duration_s']:g} s flight {figures['in_process_flight_s']:.2f} s, "
          f"step {figures['step_cost_s'] * 1e6:.0f} us", file=stream)
    for workers, f in figures['workers'].items():
        print(f"{workers} worker(s): {f['flights_per_s']:.2f} flights/s "
              f"({f['sim_seconds_per_s']:.0f} simulated s/s), scaling efficiency "
              f"{100 * f['scaling_efficiency']:.0f} %, overhead per task "
              f"{f['overhead_per_task_s'] * 1e3:.0f} ms, start-up {f['startup_s']:.1f} s",
              file=stream)
    print(f"projected: {PROJECTED_FLIGHTS} flights of {PROJECTED_DURATION_S:g} s on "
          f"{max(figures['workers'])} workers: {figures['projected_1000x500s_wall_s'] / 60:.1f} "
          'min wall', file=stream)


def main(argv=None):
    """Entry point; returns the exit status."""
    parser = argparse.ArgumentParser(prog='benchmark_campaign.sh', description=__doc__.split(
        '\n')[0])
    parser.add_argument('--campaign', default=os.path.join(
        os.environ.get('RLV_ROOT', '.'), 'campaigns', 'paper_dispersions.yaml'))
    parser.add_argument('--flights', type=int, default=8)
    parser.add_argument('--duration', type=float, default=20.0)
    parser.add_argument('--short-flights', type=int, default=20)
    parser.add_argument('--max-workers', type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument('--repeats', type=int, default=2,
                        help='batches per measurement; the fastest counts')
    parser.add_argument('--json', default=None)
    args = parser.parse_args(argv)
    counts = (args.flights, args.short_flights, args.max_workers, args.repeats)
    if min(counts) < 1 or args.duration <= 0:
        print('benchmark_campaign: error: counts must be >= 1 and --duration > 0',
              file=sys.stderr)
        return 2
    try:
        spec = spec_mod.load(args.campaign)
    except spec_mod.SpecError as err:
        print(f'benchmark_campaign: error: {err}', file=sys.stderr)
        return 2
    figures = measure(spec, args.flights, args.duration, args.short_flights, args.max_workers,
                      args.repeats)
    print_report(figures)
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as stream:
            json.dump(figures, stream, indent=2, default=str)
    return 0


if __name__ == '__main__':
    sys.exit(main())
