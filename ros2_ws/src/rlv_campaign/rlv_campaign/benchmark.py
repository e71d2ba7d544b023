"""Campaign throughput (``scripts/benchmark_campaign.sh``): the per-flight split, flights/s.

Usage::

    scripts/benchmark_campaign.sh [--durations 100,500] [--runs 60,20] [--max-workers W]
        [--repeats R] [--split-flights K] [--json FILE]

Measured, for each flight duration:

* the per-flight split, in process (CPU time of this process, median of ``--split-flights``
  dispersed flights of `campaigns/paper_dispersions.yaml`): the compiled flight
  (`ClosedLoop.run`) and what a campaign adds around it: resolving the case document
  (`flight.resolve_document`), building the loop, the summary, the envelope, writing the
  record (`results.write_record`) and the case file (`cases.write_case`), each also as a
  share of the flight;
* end to end, `runner.run_campaign` on a loopback LocalCluster of 1 .. W single-threaded
  worker processes, started and warmed (one flight per worker) beforehand: ``--runs`` runs x
  the campaign's schemes (no worst-run retention), the wall time of the whole call (case
  files, tasks, records, tables), as flights/s and simulated s per wall s, the ratio of W
  workers to 1, and the end-to-end overhead per flight: ``W wall / flights`` minus the
  flight's own time;
* the CPU time of each campaign, summed over the workers and this process (client and
  scheduler): CPU per flight, and its excess over the flight's own CPU time, the figure a
  shared machine's load does not inflate the way it inflates wall times;
* the cluster start-up (LocalCluster up and every worker through its first flight) and the
  projected wall time of 1000 runs x 3 schemes x 500 s on W workers (start-up + 3000 / the
  500 s rate).

The runs are interleaved (repeat, duration, workers) and the medians reported, with the
1-minute load average before and after: on a shared machine the load only ever adds time.
Only APIs that older versions of the package have are used, so this file also measures an
older checkout: ``OLD/.venv/bin/python path/to/this/benchmark.py`` runs it against OLD's
installed package. Benchmarks report; nothing here asserts a wall-clock figure.
"""
import argparse
import contextlib
import dataclasses
import json
import logging
import os
import statistics
import sys
import tempfile
import time

from rlv_bringup.core import closed_loop
from rlv_bringup.core import summary as summary_mod
from rlv_common import cli_args

from rlv_campaign import cases, dispersions, flight, results, runner
from rlv_campaign import spec as spec_mod

PROJECTED_FLIGHTS = 3000
PROJECTED_DURATION_S = 500.0
SPLIT_PARTS = ('resolve', 'build', 'summary', 'envelope', 'record', 'case_file')


def _median(values):
    return statistics.median(values) if values else float('nan')


def split(spec, duration, flights):
    """Median CPU time [s] of the compiled flight and of each part a campaign adds to it."""
    clock = time.process_time
    times = {name: [] for name in ('flight', *SPLIT_PARTS)}
    scheme = spec.scheme_definitions[0]
    flight.fly(spec.base_document, scheme.name, 0.01)           # imports, compiled code
    with tempfile.TemporaryDirectory(prefix='rlv-bench-') as out:
        for run in range(flights):
            seed, values = dispersions.draw_run(spec, run)
            document = cases.scheme_document(spec, scheme, seed, values)
            mark = clock()
            run_spec = flight.resolve_document(document, scheme.source, duration, scheme.law)
            times['resolve'].append(clock() - mark)
            mark = clock()
            loop = closed_loop.ClosedLoop(run_spec)
            times['build'].append(clock() - mark)
            mark = clock()
            result = loop.run()
            times['flight'].append(clock() - mark)
            mark = clock()
            summary = summary_mod.summarize(result.timeseries, run_spec.as_dict(), 1.0,
                                            status=result.status)
            times['summary'].append(clock() - mark)
            mark = clock()
            bins = flight.envelope(result.timeseries, run_spec.dt, spec.envelope_step)
            record = {'run': run, 'scenario': scheme.name, 'seed': seed, 'dispersion': values,
                      'case_file': cases.case_relpath(scheme, run), 'worker': None,
                      'status': 'ok', 'cause': None, 'summary': summary,
                      'envelope': [[None if v != v else float(v) for v in row]
                                   for row in bins]}
            times['envelope'].append(clock() - mark)
            mark = clock()
            results.write_record(out, record)
            times['record'].append(clock() - mark)
            mark = clock()
            cases.write_case(out, spec, run, seed, values, document)
            times['case_file'].append(clock() - mark)
    return {name: _median(values) for name, values in times.items()}


def _warm(duration=0.01, scenario='proposed'):
    """Run on every worker: imports and the compiled code's first call."""
    campaign = spec_mod.load(os.path.join(os.environ.get('RLV_ROOT', '.'), 'campaigns',
                                          'paper_dispersions.yaml'))
    flight.fly(campaign.base_document, scenario, duration)
    return os.getpid()


def start_cluster(workers):
    """A warmed loopback LocalCluster and its client; returns (cluster, client, seconds)."""
    from distributed import Client, LocalCluster  # noqa: PLC0415 - 0.8 s, benchmark only
    logging.getLogger('distributed').setLevel(logging.ERROR)
    start = time.perf_counter()
    # A checkout without `runner.worker_environ` starts its workers with Dask's defaults.
    environ = getattr(runner, 'worker_environ', contextlib.nullcontext)
    with environ():
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               host='127.0.0.1', dashboard_address='127.0.0.1:0',
                               silence_logs=logging.ERROR)
    client = Client(cluster)
    client.run(_warm)
    return cluster, client, time.perf_counter() - start


def _cpu_seconds():
    """CPU time of this process [s] (run on a worker: the worker's)."""
    return time.process_time()


def campaign_cost(spec, client):
    """Wall time and CPU time [s] of `runner.run_campaign` of ``spec`` on ``client``'s
    scheduler: CPU summed over the workers and this process (client and scheduler)."""
    with tempfile.TemporaryDirectory(prefix='rlv-bench-campaign-') as out:
        workers_before = client.run(_cpu_seconds)
        own_before = time.process_time()
        start = time.perf_counter()
        info = runner.run_campaign(spec, out, scheduler=client.scheduler.address, quiet=True)
        wall = time.perf_counter() - start
        own = time.process_time() - own_before
        workers_after = client.run(_cpu_seconds)
    if not info['complete']:
        raise RuntimeError(f'benchmark campaign incomplete: {info["status_counts"]}')
    workers = sum(workers_after[w] - workers_before.get(w, 0.0) for w in workers_after)
    return wall, workers + own


def measure(spec, durations, runs, max_workers, repeats, split_flights):
    """All figures of the module docstring as a dict."""
    out = {'load_average_start': os.getloadavg(), 'cpu_count': os.cpu_count(),
           'schemes': len(spec.scenarios), 'durations_s': list(durations),
           'runs': list(runs), 'repeats': repeats, 'split': {}, 'campaigns': {}}
    for duration in durations:
        out['split'][duration] = split(spec, duration, split_flights)
    clusters = {w: start_cluster(w) for w in range(1, max_workers + 1)}
    for _, client, _ in clusters.values():
        client.run(_warm, 0.01, 'steso')
        client.run(_warm, 0.01, 'compared')
    out['startup_s'] = {w: clusters[w][2] for w in clusters}
    walls = {(d, w): [] for d in durations for w in clusters}
    cpus = {(d, w): [] for d in durations for w in clusters}
    try:
        for _ in range(repeats):
            for duration, count in zip(durations, runs):
                campaign = dataclasses.replace(
                    spec.with_overrides(runs=count, duration=duration), retain_worst=0)
                for workers, (_, client, _) in clusters.items():
                    wall, cpu = campaign_cost(campaign, client)
                    walls[duration, workers].append(wall)
                    cpus[duration, workers].append(cpu)
    finally:
        for cluster, client, _ in clusters.values():
            client.close()
            cluster.close()
    for duration, count in zip(durations, runs):
        flights = count * len(spec.scenarios)
        own = out['split'][duration]['flight']
        figures = {}
        for workers in clusters:
            wall = _median(walls[duration, workers])
            cpu = _median(cpus[duration, workers]) / flights
            figures[workers] = {
                'walls_s': walls[duration, workers], 'flights': flights,
                'flights_per_s': flights / wall, 'sim_s_per_s': flights * duration / wall,
                'overhead_per_flight_s': workers * wall / flights - own,
                'overhead_fraction': (workers * wall / flights - own) / own,
                'cpu_per_flight_s': cpu, 'cpu_overhead_fraction': (cpu - own) / own,
                'flights_per_cpu_s': 1.0 / cpu}
        for workers in clusters:
            figures[workers]['speedup'] = figures[workers]['flights_per_s'] / \
                figures[1]['flights_per_s']
        out['campaigns'][duration] = figures
    if PROJECTED_DURATION_S in out['campaigns']:
        top = out['campaigns'][PROJECTED_DURATION_S][max_workers]
        out['projected_3000x500s_s'] = (out['startup_s'][max_workers]
                                        + PROJECTED_FLIGHTS / top['flights_per_s'])
        # The same on W cores of its own: the CPU per flight spread over W workers.
        out['projected_3000x500s_cpu_s'] = (PROJECTED_FLIGHTS * top['cpu_per_flight_s']
                                            / max_workers)
    out['load_average_end'] = os.getloadavg()
    return out


def print_report(figures, stream=sys.stdout):
    """Human-readable lines of `measure`'s figures."""
    def say(text):
        print(text, file=stream)
    say(f"load average at start {figures['load_average_start'][0]:.2f}, end "
        f"{figures['load_average_end'][0]:.2f} ({figures['cpu_count']} cores)")
    for duration, parts in figures['split'].items():
        own = parts['flight']
        added = sum(parts[name] for name in SPLIT_PARTS)
        items = ', '.join(f'{name} {parts[name] * 1e3:.1f}' for name in SPLIT_PARTS)
        say(f'split of a {duration:g} s flight [ms CPU]: flight {own * 1e3:.1f}; {items}; '
            f'added {added * 1e3:.1f} = {100 * added / own:.0f} % of the flight')
    for workers, seconds in figures['startup_s'].items():
        say(f'start-up, {workers} worker(s): {seconds:.1f} s (cluster + first flight)')
    for duration, by_workers in figures['campaigns'].items():
        for workers, f in by_workers.items():
            say(f"{duration:g} s flights, {workers} worker(s): {f['flights_per_s']:.2f} "
                f"flights/s ({f['sim_s_per_s']:.0f} simulated s/s, x{f['speedup']:.2f} of "
                f"1 worker), overhead {f['overhead_per_flight_s'] * 1e3:.0f} ms per flight = "
                f"{100 * f['overhead_fraction']:.0f} % of the flight (median of "
                f"{len(f['walls_s'])}: {', '.join(f'{w:.1f}' for w in f['walls_s'])} s for "
                f"{f['flights']} flights); CPU {f['cpu_per_flight_s'] * 1e3:.0f} ms per "
                f"flight (workers + client + scheduler) = flight + "
                f"{100 * f['cpu_overhead_fraction']:.0f} %")
    if 'projected_3000x500s_s' in figures:
        say(f"projected: 1000 runs x 3 schemes x 500 s on {max(figures['startup_s'])} "
            f"workers: {figures['projected_3000x500s_s'] / 60:.1f} min at this load, "
            f"{figures['projected_3000x500s_cpu_s'] / 60:.1f} min of its CPU per worker")


def _numbers(text, kind, name):
    try:
        values = [kind(v) for v in text.split(',')]
    except ValueError:
        raise argparse.ArgumentTypeError(f'{name}: comma-separated numbers') from None
    if not values or min(values) <= 0:
        raise argparse.ArgumentTypeError(f'{name}: numbers > 0')
    return values


def main(argv=None):
    """Entry point; returns the exit status."""
    parser = cli_args.ArgumentParser(prog='benchmark_campaign.sh',
                                     description=__doc__.split('\n')[0])
    parser.add_argument('--campaign', default=os.path.join(
        os.environ.get('RLV_ROOT', '.'), 'campaigns', 'paper_dispersions.yaml'))
    parser.add_argument('--durations', default=[100.0, 500.0],
                        type=lambda t: _numbers(t, float, '--durations'))
    parser.add_argument('--runs', default=[60, 20], type=lambda t: _numbers(t, int, '--runs'),
                        help='runs per campaign, one per duration')
    parser.add_argument('--max-workers', type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument('--repeats', type=int, default=3)
    parser.add_argument('--split-flights', type=int, default=7)
    parser.add_argument('--json', default=None)
    args = parser.parse_args(argv)
    if len(args.runs) != len(args.durations):
        print('benchmark_campaign: error: --runs needs one count per --durations entry',
              file=sys.stderr)
        return 2
    if min(args.max_workers, args.repeats, args.split_flights) < 1:
        print('benchmark_campaign: error: --max-workers, --repeats and --split-flights must '
              'be >= 1', file=sys.stderr)
        return 2
    try:
        spec = spec_mod.load(args.campaign)
    except spec_mod.SpecError as err:
        print(f'benchmark_campaign: error: {err}', file=sys.stderr)
        return 2
    figures = measure(spec, args.durations, args.runs, args.max_workers, args.repeats,
                      args.split_flights)
    print_report(figures)
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as stream:
            json.dump(figures, stream, indent=2, default=str)
    return 0


if __name__ == '__main__':
    sys.exit(main())
