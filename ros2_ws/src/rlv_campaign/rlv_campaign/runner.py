"""Running a campaign on Dask: flights in batched tasks, results as they complete.

Executive summary
-----------------
`run_campaign` submits the (run, scenario) flights that are not already on disk, in tasks of
several flights (`rlv_campaign.tasks.fly_batch`, `tasks.batch_size`), writes the case files
while the workers fly, and stores every record as its task completes
(`rlv_campaign.results`), so an interrupted campaign keeps every finished flight and
``--resume`` flies only the rest.

* Cluster: a `distributed.LocalCluster` on 127.0.0.1 (one single-threaded worker process per
  core, no dashboard) unless ``scheduler`` names an existing one (``tcp://HOST:PORT``), which
  is how a campaign spreads over machines (dask-jobqueue, Kubernetes, SSH; docs/campaigns.md).
* Faults: a flight that diverges is a row with status ``diverged`` and its cause; a flight
  that raises is a row with status ``failed``; a task whose worker dies is re-run by the
  scheduler on another worker (the record's key is (run, scenario), so a re-run cannot
  duplicate it); a batch that keeps killing workers is split into one task per flight, and
  a flight that keeps killing workers becomes a ``failed`` row.
* Per-flight cost outside the flight itself (docs/campaigns.md, "Throughput"): a case
  document per run is built once and shared by its named scenarios; a task carries several
  flights; results are fetched as they complete while the client writes case files and
  rows; the client keeps no per-flight state beyond the records it writes.
* Progress with rate and ETA on stderr, at most every `PROGRESS_PERIOD_S`.
* Retention: after the flights, the K worst runs per scenario are flown again with their
  full time series kept (a flight is deterministic, so the re-flight is that run).
"""
import contextlib
import importlib.metadata as metadata
import json
import logging
import os
import platform
import signal
import subprocess
import sys
import time

from rlv_bringup.core import closed_loop
import yaml

from rlv_campaign import cases, dispatch, results
from rlv_campaign import dispersions as draws
from rlv_campaign import flight as flight_mod
from rlv_campaign import spec as spec_mod

# Importable from here as before: the interruption, the worker side.
from rlv_campaign.exits import CampaignInterrupted
from rlv_campaign.tasks import failed_record, fly_batch, fly_task  # noqa: F401

# `distributed` is imported where a cluster is used, not here: it takes 0.8 s to import, which
# the CLI's input checks (exit 2 before anything starts) would otherwise wait for.
PROGRESS_PERIOD_S = 2.0
LOOPBACK = '127.0.0.1'
# The allocator settings of the worker processes of a LocalCluster started here (Dask sets
# MALLOC_TRIM_THRESHOLD_=65536, which also stops glibc from raising its mmap threshold: every
# array above 128 KiB, e.g. each column block of a flight's summary, is then mapped and
# unmapped again, page by page; a 500 s summary took 330 ms of CPU instead of 120 ms).
# Arrays up to 32 MiB (glibc's own ceiling for that threshold) come from the heap, and up to
# 64 MiB of free heap is kept for the next flight (docs/campaigns.md, "Worker settings").
WORKER_MALLOC_ENVIRON = {'MALLOC_MMAP_THRESHOLD_': str(32 * 2 ** 20),
                         'MALLOC_TRIM_THRESHOLD_': str(64 * 2 ** 20)}


def prepare_documents(spec, runs=None):
    """Draw every run (or those in ``runs``) and build its case documents, in memory.

    Returns ``{run: (seed, values, {scheme: (document, case file relative to out_dir)})}``;
    the named scenarios share one document per run, each variant has its own.
    """
    prepared = {}
    for run in range(spec.runs) if runs is None else runs:
        seed, values = draws.draw_run(spec, run)
        documents = {}
        for scheme in spec.scheme_definitions:
            relpath = cases.case_relpath(scheme, run)
            shared = next((doc for doc, rel in documents.values() if rel == relpath), None)
            document = shared or cases.scheme_document(spec, scheme, seed, values)
            documents[scheme.name] = (document, relpath)
        prepared[run] = (seed, values, documents)
    return prepared


def write_cases(out_dir, spec, prepared, runs=None):
    """Write the case files of the prepared runs (or of those in ``runs``), one per document."""
    for run in sorted(prepared) if runs is None else runs:
        seed, values, documents = prepared[run]
        written = set()
        for scheme in spec.scheme_definitions:
            document, relpath = documents[scheme.name]
            if relpath not in written:
                cases.write_case(out_dir, spec, run, seed, values, document, relpath, scheme)
                written.add(relpath)


def prepare_cases(spec, out_dir):
    """Draw every run and write its case files; returns `prepare_documents`' dict."""
    prepared = prepare_documents(spec)
    write_cases(out_dir, spec, prepared)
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
    # The scheduler's HTTP routes (health, metrics; no dashboard) on loopback too, on a free
    # port: the default 8787 collides with any other cluster on the machine.
    previous = _set_sigint(signal.SIG_IGN)
    try:
        with worker_environ():
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   host=LOOPBACK, dashboard_address=f'{LOOPBACK}:0',
                                   silence_logs=logging.ERROR)
    finally:
        _set_sigint(previous)
    return Client(cluster), cluster


@contextlib.contextmanager
def worker_environ():
    """A context in which the worker processes a LocalCluster spawns get
    `WORKER_MALLOC_ENVIRON` besides Dask's own pre-spawn variables (one BLAS / OpenMP thread).

    Dask lets this process's environment override its config, and each Nanny copies its
    variables into this process's environment; so a process that started a cluster before
    (a test session, a notebook) would hand the next cluster Dask's 64 KiB trim threshold. The
    variables are therefore set in the environment too while the cluster starts, then restored
    (the config entry is still needed: Dask only passes on the variables its config names).
    Other allocator settings: start a cluster of your own and pass ``--scheduler``.
    """
    import dask  # noqa: PLC0415 - with distributed, only when a cluster is started
    key = 'distributed.nanny.pre-spawn-environ'
    saved = {name: os.environ.get(name) for name in WORKER_MALLOC_ENVIRON}
    os.environ.update(WORKER_MALLOC_ENVIRON)
    try:
        with dask.config.set({key: {**dask.config.get(key, {}), **WORKER_MALLOC_ENVIRON}}):
            yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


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


def _retain_worst(client, spec, out_dir, records):
    """Re-fly the K worst runs per scenario with the full time series kept."""
    jobs = []
    for scenario in spec.scenarios:
        for run in results.worst_runs(records, scenario, spec.worst_metric, spec.retain_worst):
            jobs.append((run, scenario))
    prepared = prepare_documents(spec, sorted({run for run, _ in jobs}))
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


def refly_command(spec, out_dir, run, scheme_name):
    """The command that re-flies one (run, scheme) in the node graph."""
    scheme = spec.scheme(scheme_name)
    case = os.path.join(out_dir, cases.case_relpath(scheme, run))
    law = f' --controller {scheme.law}' if scheme.law else ''
    return (f'scripts/run_sim.sh --params {case} --scenario {scheme.source}{law} '
            f'--duration {spec.duration:g}')


def worst_case(spec, out_dir, records):
    """The worst flight of the campaign by ``spec.worst_metric`` (unfinished flights first)
    and the command that re-flies it; None without records."""
    record = results.worst_record(records, spec.worst_metric)
    if record is None:
        return None
    value = results.flatten(record.get('summary') or {}).get(spec.worst_metric)
    return {'run': record['run'], 'scenario': record['scenario'], 'status': record['status'],
            'metric': spec.worst_metric, 'value': value, 'case_file': record['case_file'],
            'refly': refly_command(spec, out_dir, record['run'], record['scenario'])}


def slot_count(client):
    """Worker threads of the client's cluster (at least 1)."""
    workers = client.scheduler_info()['workers'].values()
    return max(sum(int(w.get('nthreads', 1)) for w in workers), 1)


def run_campaign(spec, out_dir, workers=None, scheduler=None, quiet=False, client=None,
                 batch_size=None):
    """Fly every (run, scenario) of ``spec`` not yet in ``out_dir``; write the results.

    ``client``: an existing Dask client to use (and leave open) instead of connecting to
    ``scheduler`` or starting a LocalCluster of ``workers``; ``batch_size``: flights per
    Dask task (default `tasks.batch_size`). Returns the campaign.json dict. Raises
    `CampaignInterrupted` after writing what finished when interrupted (the caller exits
    130/143).
    """
    start_wall = time.time()
    start = time.monotonic()
    timings = {}
    load_start = os.getloadavg()[0]
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, results.CAMPAIGN_YAML), 'w', encoding='utf-8') as stream:
        yaml.safe_dump(spec.to_document(), stream, sort_keys=False)
    first_run = prepare_documents(spec, [0])
    check_flyable(spec, first_run)
    first = _task_arguments(spec, first_run, 0, spec.scenarios[0])
    dt = flight_mod.resolve_document(first[2], first[4], spec.duration, first[5]).dt
    done = results.completed_keys(out_dir)
    pending = [(run, scenario) for run in range(spec.runs) for scenario in spec.scenarios
               if (run, scenario) not in done]
    progress = Progress(len(pending), quiet=quiet)
    if not quiet:
        print(f'campaign: {spec.runs} runs x {len(spec.scenarios)} scenarios, '
              f'{len(done)} already flown, {len(pending)} to fly -> {out_dir}',
              file=sys.stderr, flush=True)
    timings['prepare_s'] = time.monotonic() - start
    own_client = client is None
    if own_client:
        client, cluster = connect(workers, scheduler)
    else:
        cluster = None
    timings['connect_s'] = time.monotonic() - start - timings['prepare_s']
    interrupted = None
    retained = []
    records = []
    dispatched = None
    try:
        address = client.scheduler.address
        cluster_workers = sorted(client.scheduler_info()['workers'])
        if not quiet:
            print(f'campaign: scheduler {address}, {len(cluster_workers)} workers',
                  file=sys.stderr, flush=True)
        progress.restart()
        mark = time.monotonic()
        try:
            dispatched = dispatch.fly_pending(client, spec, out_dir, pending, dt, progress,
                                              slot_count(client), prepare_documents,
                                              write_cases, batch_size)
            timings['flights_s'] = time.monotonic() - mark
            records = results.read_records(out_dir, spec.scenarios, spec.runs)
            if spec.retain_worst:
                mark = time.monotonic()
                retained = _retain_worst(client, spec, out_dir, records)
                timings['retain_s'] = time.monotonic() - mark
        except CampaignInterrupted as err:
            interrupted = err
            records = results.read_records(out_dir, spec.scenarios, spec.runs)
    finally:
        if own_client:
            client.close()
        if cluster is not None:
            cluster.close()
    mark = time.monotonic()
    results.write_table(out_dir, records)
    results.write_envelope(out_dir, records, spec.scenarios, spec.envelope_step)
    timings['tables_s'] = time.monotonic() - mark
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
        'timings_s': timings,
        'tasks': dispatched,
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
        'worst': worst_case(spec, out_dir, records),
    }
    results.write_json(os.path.join(out_dir, results.CAMPAIGN_JSON), info)
    if interrupted is not None:
        raise interrupted
    return info
