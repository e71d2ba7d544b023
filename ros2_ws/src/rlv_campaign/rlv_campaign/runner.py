"""Running a campaign on Dask: one task per (run, scenario), results as they complete.

Executive summary
-----------------
`run_campaign` writes the case files, submits one `fly_task` per (run, scenario) that is not
already on disk, and stores every result as it completes (`rlv_campaign.results`), so an
interrupted campaign keeps every finished flight and ``--resume`` flies only the rest.

* Cluster: a `distributed.LocalCluster` on 127.0.0.1 (one single-threaded worker process per
  core, no dashboard) unless ``scheduler`` names an existing one (``tcp://HOST:PORT``), which
  is how a campaign spreads over machines (dask-jobqueue, Kubernetes, SSH; docs/campaigns.md).
* Faults: a flight that diverges is a row with status ``diverged`` and its cause; a flight
  that raises is a row with status ``failed``; a task whose worker dies is re-run by the
  scheduler on another worker (the record's key is (run, scenario), so a re-run cannot
  duplicate it); a task that keeps killing workers becomes a ``failed`` row.
* Progress with rate and ETA on stderr, at most every `PROGRESS_PERIOD_S`.
* Retention: after the flights, the K worst runs per scenario are flown again with their
  full time series kept (a flight is deterministic, so the re-flight is that run).
"""
import importlib.metadata as metadata
import json
import logging
import os
import platform
import signal
import subprocess
import sys
import time
import uuid

from rlv_bringup.core import closed_loop
import yaml

from rlv_campaign import cases, results
from rlv_campaign import dispersions as draws
from rlv_campaign import flight as flight_mod
from rlv_campaign import spec as spec_mod

# `distributed` is imported where a cluster is used, not here: it takes 0.8 s to import, which
# the CLI's input checks (exit 2 before anything starts) would otherwise wait for.
PROGRESS_PERIOD_S = 2.0
LOOPBACK = '127.0.0.1'


class CampaignInterrupted(Exception):
    """Ctrl-C or SIGTERM during the flights; ``exit_status`` is 130 or 143."""

    def __init__(self, exit_status):
        super().__init__(f'interrupted (exit {exit_status})')
        self.exit_status = exit_status


def _worker_address():
    try:
        from distributed import get_worker  # noqa: PLC0415 (0.8 s, see the top)
        return get_worker().address
    except (ImportError, ValueError):
        return f'local:{os.getpid()}'


def fly_task(run, scenario, seed, values, document, duration, dt, envelope_step, case_file,
             source=None, law=None):
    """Fly one (run, scenario) on a worker; always returns a record, never raises.

    ``scenario`` names the record (a campaign scheme); ``source`` is the named scenario it
    flies (the scheme itself when None) and ``law`` a variant's control law.
    """
    record = {'run': run, 'scenario': scenario, 'seed': seed, 'case_file': case_file,
              'worker': _worker_address(), 'dispersion': values, 'cause': None,
              'summary': None, 'envelope': None}
    try:
        flown = flight_mod.fly(document, source or scenario, duration, keep_series=True,
                               label=case_file, controller=law,
                               variant=scenario if source not in (None, scenario) else None)
    except Exception as err:  # noqa: BLE001 - a row with its cause, never a crash
        record.update(status=flight_mod.STATUS_FAILED, cause=f'{type(err).__name__}: {err}')
        return record
    bins = flight_mod.envelope(flown.timeseries, dt, envelope_step)
    record.update(status=flown.status, cause=flown.message or None, summary=flown.summary,
                  envelope=[[_json_float(v) for v in row] for row in bins])
    return record


def _json_float(value):
    value = float(value)
    return value if value == value and abs(value) != float('inf') else None


def failed_record(run, scenario, seed, values, case_file, error):
    """The record of a task that could not return (e.g. it killed every worker it ran on)."""
    return {'run': run, 'scenario': scenario, 'seed': seed, 'case_file': case_file,
            'worker': None, 'dispersion': values, 'status': flight_mod.STATUS_FAILED,
            'cause': f'{type(error).__name__}: {error}', 'summary': None, 'envelope': None}


def prepare_cases(spec, out_dir):
    """Draw every run, write its case files.

    Returns ``{run: (seed, values, {scheme: (document, case file relative to out_dir)})}``;
    the named scenarios share one document per run, each variant has its own.
    """
    prepared = {}
    for run in range(spec.runs):
        seed, values = draws.draw_run(spec, run)
        documents = {}
        for scheme in spec.scheme_definitions:
            relpath = cases.case_relpath(scheme, run)
            shared = next((doc for doc, rel in documents.values() if rel == relpath), None)
            document = shared or cases.scheme_document(spec, scheme, seed, values)
            if shared is None:
                cases.write_case(out_dir, spec, run, seed, values, document, relpath, scheme)
            documents[scheme.name] = (document, relpath)
        prepared[run] = (seed, values, documents)
    return prepared


def _task_arguments(spec, prepared, run, name):
    """``(seed, values, document, case_file, source, law)`` of one (run, scheme)."""
    seed, values, documents = prepared[run]
    document, case_file = documents[name]
    scheme = spec.scheme(name)
    return seed, values, document, case_file, scheme.source, scheme.law


def check_flyable(spec, prepared):
    """Resolve run 0's case for every scheme (bad parameters fail before any flight)."""
    for scenario in spec.scenarios:
        _, _, document, _, source, law = _task_arguments(spec, prepared, 0, scenario)
        try:
            run_spec = flight_mod.resolve_document(document, source, spec.duration, law)
            closed_loop.ClosedLoop(run_spec)
        except (ValueError, OSError, KeyError, closed_loop.ComponentError) as err:
            raise spec_mod.SpecError(f'run 0 of {scenario} cannot be built from its case: '
                                     f'{type(err).__name__}: {err}') from None


def connect(workers=None, scheduler=None):
    """A Dask client: to ``scheduler`` if given, else to a new loopback LocalCluster."""
    from distributed import Client, LocalCluster  # noqa: PLC0415 (0.8 s, see the top)
    if scheduler:
        return Client(scheduler, timeout='30s'), None
    workers = workers or os.cpu_count() or 1
    # The worker processes inherit an ignored SIGINT: a Ctrl-C in the terminal reaches the
    # whole process group, and only this process should act on it (it closes the cluster).
    previous = _set_sigint(signal.SIG_IGN)
    try:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               host=LOOPBACK, dashboard_address=None,
                               silence_logs=logging.ERROR)
    finally:
        _set_sigint(previous)
    return Client(cluster), cluster


def _set_sigint(handler):
    """Install a SIGINT handler; returns the previous one (None off the main thread)."""
    if handler is None:
        return None
    try:
        return signal.signal(signal.SIGINT, handler)
    except ValueError:
        return None


class Progress:
    """Done/total, rate and ETA on a stream, at most every `PROGRESS_PERIOD_S`."""

    def __init__(self, total, stream=sys.stderr, quiet=False):
        self.total = total
        self.done = 0
        self.counts = {}
        self.start = time.monotonic()
        self.last = -PROGRESS_PERIOD_S
        self.stream = stream
        self.quiet = quiet

    def restart(self):
        """Count time from now (the cluster is up, the flights are submitted)."""
        self.start = time.monotonic()

    def update(self, status, force=False):
        """Count one finished flight and print a line when due."""
        self.done += 1
        self.counts[status] = self.counts.get(status, 0) + 1
        now = time.monotonic() - self.start
        if self.quiet or not (force or now - self.last >= PROGRESS_PERIOD_S
                              or self.done == self.total):
            return
        self.last = now
        rate = self.done / now if now > 0 else 0.0
        remaining = (self.total - self.done) / rate if rate > 0 else float('inf')
        counts = ' '.join(f'{name} {count}' for name, count in sorted(self.counts.items()))
        print(f'campaign: {self.done}/{self.total} flights ({100 * self.done / self.total:5.1f} %)'
              f'  {rate:6.2f} flights/s  ETA {_duration(remaining)}  [{counts}]',
              file=self.stream, flush=True)


def _duration(seconds):
    if seconds == float('inf'):
        return '--:--'
    minutes, secs = divmod(int(round(seconds)), 60)
    hours, minutes = divmod(minutes, 60)
    return f'{hours:d}:{minutes:02d}:{secs:02d}' if hours else f'{minutes:02d}:{secs:02d}'


def _submit_flights(client, spec, prepared, pending, dt):
    token = uuid.uuid4().hex[:8]
    futures = {}
    for run, scenario in pending:
        seed, values, document, case_file, source, law = _task_arguments(spec, prepared, run,
                                                                         scenario)
        future = client.submit(fly_task, run, scenario, seed, values, document, spec.duration,
                               dt, spec.envelope_step, case_file, source, law,
                               key=f'fly-{scenario}-{run:05d}-{token}', pure=False)
        futures[future] = (run, scenario)
    return futures


def _collect(futures, spec, prepared, out_dir, progress):
    from distributed import as_completed  # noqa: PLC0415 (0.8 s, see the top)
    for future in as_completed(list(futures)):
        run, scenario = futures[future]
        if future.status == 'finished':
            record = future.result()
        else:
            seed, values, _, case_file, _, _ = _task_arguments(spec, prepared, run, scenario)
            record = failed_record(run, scenario, seed, values, case_file, future.exception())
        results.write_record(out_dir, record)
        progress.update(record['status'])
        future.release()


def _retain_worst(client, spec, out_dir, records, prepared):
    """Re-fly the K worst runs per scenario with the full time series kept."""
    jobs = []
    for scenario in spec.scenarios:
        for run in results.worst_runs(records, scenario, spec.worst_metric, spec.retain_worst):
            jobs.append((run, scenario))
    futures = {}
    for run, scenario in jobs:
        _, _, document, case_file, source, law = _task_arguments(spec, prepared, run, scenario)
        future = client.submit(_fly_series, document, source, spec.duration, case_file, law,
                               pure=False)
        futures[future] = (run, scenario)
    retained = []
    from distributed import as_completed  # noqa: PLC0415 (0.8 s, see the top)
    for future in as_completed(list(futures)):
        run, scenario = futures[future]
        if future.status != 'finished':
            continue
        series = future.result()
        path = results.timeseries_path(out_dir, scenario, run)
        results.write_timeseries(path, series)
        retained.append({'run': run, 'scenario': scenario,
                         'file': os.path.relpath(path, out_dir)})
    retained.sort(key=lambda item: (item['scenario'], item['run']))
    return retained


def _fly_series(document, scenario, duration, case_file, law=None):
    return flight_mod.fly(document, scenario, duration, keep_series=True,
                          label=case_file, controller=law).timeseries


def _previous_wall(out_dir):
    """Wall time of the earlier sessions of a resumed campaign [s] (0 for a new one)."""
    path = os.path.join(out_dir, results.CAMPAIGN_JSON)
    try:
        with open(path, encoding='utf-8') as stream:
            return float(json.load(stream).get('wall_time_all_sessions_s', 0.0))
    except (OSError, ValueError):
        return 0.0


def versions():
    """Versions of what computed the results (campaign.json)."""
    out = {'python': platform.python_version(), 'platform': platform.platform()}
    for name in ('numpy', 'scipy', 'pyarrow', 'dask', 'distributed', 'numba', 'rlv_bringup',
                 'rlv_dynamics', 'rlv_controller', 'rlv_observer', 'rlv_guidance',
                 'rlv_campaign'):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    out['git_commit'] = _git_commit()
    return out


def _git_commit():
    root = os.environ.get('RLV_ROOT')
    if not root:
        return None
    try:
        done = subprocess.run(['git', '-C', root, 'rev-parse', 'HEAD'], capture_output=True,
                              text=True, timeout=10, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return done.stdout.strip() or None


def run_campaign(spec, out_dir, workers=None, scheduler=None, quiet=False):
    """Fly every (run, scenario) of ``spec`` not yet in ``out_dir``; write the results.

    Returns the campaign.json dict. Raises `CampaignInterrupted` after writing what finished
    when interrupted (the caller exits 130/143).
    """
    start_wall = time.time()
    start = time.monotonic()
    load_start = os.getloadavg()[0]
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, results.CAMPAIGN_YAML), 'w', encoding='utf-8') as stream:
        yaml.safe_dump(spec.to_document(), stream, sort_keys=False)
    prepared = prepare_cases(spec, out_dir)
    check_flyable(spec, prepared)
    first = _task_arguments(spec, prepared, 0, spec.scenarios[0])
    dt = flight_mod.resolve_document(first[2], first[4], spec.duration, first[5]).dt
    done = results.completed_keys(out_dir)
    pending = [(run, scenario) for run in range(spec.runs) for scenario in spec.scenarios
               if (run, scenario) not in done]
    progress = Progress(len(pending), quiet=quiet)
    if not quiet:
        print(f'campaign: {spec.runs} runs x {len(spec.scenarios)} scenarios, '
              f'{len(done)} already flown, {len(pending)} to fly -> {out_dir}',
              file=sys.stderr, flush=True)
    client, cluster = connect(workers, scheduler)
    interrupted = None
    retained = []
    try:
        address = client.scheduler.address
        cluster_workers = sorted(client.scheduler_info()['workers'])
        if not quiet:
            print(f'campaign: scheduler {address}, {len(cluster_workers)} workers',
                  file=sys.stderr, flush=True)
        futures = _submit_flights(client, spec, prepared, pending, dt)
        progress.restart()
        try:
            _collect(futures, spec, prepared, out_dir, progress)
            records = results.read_records(out_dir, spec.scenarios, spec.runs)
            if spec.retain_worst:
                retained = _retain_worst(client, spec, out_dir, records, prepared)
        except CampaignInterrupted as err:
            interrupted = err
            client.cancel(list(futures))
            records = results.read_records(out_dir, spec.scenarios, spec.runs)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    results.write_table(out_dir, records)
    results.write_envelope(out_dir, records, spec.scenarios, spec.envelope_step)
    wall = time.monotonic() - start
    statuses = {}
    for record in records:
        statuses[record['status']] = statuses.get(record['status'], 0) + 1
    info = {
        'spec': spec.as_dict(),
        'versions': versions(),
        'scheduler': address,
        'cluster_workers': cluster_workers,
        'workers_that_ran_tasks': sorted({r['worker'] for r in records if r['worker']}),
        'started_utc': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime(start_wall)),
        'wall_time_s': wall,
        'load_average_1min': [load_start, os.getloadavg()[0]],
        'cpu_count': os.cpu_count(),
        'wall_time_all_sessions_s': _previous_wall(out_dir) + wall,
        'flights_this_session': progress.done,
        'flights_total': len(records),
        'expected_flights': spec.runs * len(spec.scenarios),
        'status_counts': statuses,
        'complete': len(records) == spec.runs * len(spec.scenarios),
        'interrupted': interrupted is not None,
        'retained_timeseries': retained,
    }
    results.write_json(os.path.join(out_dir, results.CAMPAIGN_JSON), info)
    if interrupted is not None:
        raise interrupted
    return info
