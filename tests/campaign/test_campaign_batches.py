"""Flights in batched Dask tasks: the same records as one by one, and no flight lost to a
batch that dies.

A batch is several flights in one task (`rlv_campaign.tasks.fly_batch`); it must return
exactly the records its flights return alone (apart from the wall clock). When a task of a
batch cannot complete (its worker died and the scheduler gives up), the batch is split into
one task per flight: on a real LocalCluster whose scheduler gives up at the first worker
death (and blames every task the dead worker held, so a flight beside the culprit is blamed
too, which the quarantine of `rlv_campaign.dispatch` undoes), a flight that kills its worker
process becomes one ``failed`` row naming the cause while every other flight of its batch
flies; no row is lost or duplicated.
"""
import os
import sys

from campaign_helpers import write_campaign
import cloudpickle
import dask
import pytest
from rlv_campaign import dispatch, results, runner, tasks
from rlv_campaign import spec as spec_mod

DURATION_S = 2.0
WALL_CLOCK_KEYS = ('wall_time_s', 'real_time_factor')
POISON = (1, 'proposed')


def _without_wall_clock(record):
    record = dict(record)
    record['summary'] = {k: v for k, v in record['summary'].items() if k not in WALL_CLOCK_KEYS}
    return record


@pytest.fixture(scope='module')
def campaign(tmp_path_factory):
    path = write_campaign(tmp_path_factory.mktemp('batches') / 'c.yaml', runs=3,
                          duration=DURATION_S, seed=5, retain_worst=0)
    return spec_mod.load(str(path))


def _flights(campaign, runs):
    prepared = runner.prepare_documents(campaign, runs)
    flights = []
    for run in runs:
        seed, values, documents = prepared[run]
        for scheme in campaign.scheme_definitions:
            document, case_file = documents[scheme.name]
            flights.append((run, scheme.name, seed, values, document, case_file,
                            scheme.source, scheme.law))
    return flights


def test_a_batch_returns_the_records_of_its_flights_flown_one_by_one(campaign):
    flights = _flights(campaign, [0, 2])
    batch = tasks.fly_batch(flights, DURATION_S, 0.01, campaign.envelope_step)
    alone = [tasks.fly_task(run, name, seed, values, document, DURATION_S, 0.01,
                            campaign.envelope_step, case_file, source, law)
             for run, name, seed, values, document, case_file, source, law in flights]
    assert [(r['run'], r['scenario']) for r in batch] == [(f[0], f[1]) for f in flights]
    assert all(r['status'] == 'ok' for r in batch)
    assert [_without_wall_clock(r) for r in batch] == [_without_wall_clock(r) for r in alone]


@pytest.mark.parametrize('pending, duration, slots, expected', [
    (3000, 500.0, 2, 2),      # 1000 simulated s per task: two 500 s flights
    (3000, 30.0, 2, 33),
    (30, 30.0, 2, 4),         # at least 4 tasks per worker thread: ceil(30 / 8)
    (5, 0.01, 2, 1),
    (10, 2000.0, 1, 1),       # a flight longer than the target is a task of its own
])
def test_batch_size_targets_simulated_time_and_keeps_every_worker_busy(pending, duration,
                                                                       slots, expected):
    assert tasks.batch_size(pending, duration, slots) == expected
    assert [len(b) for b in tasks.batches(list(range(7)), 3)] == [3, 3, 1]


def poisoned_batch(flights, duration, dt, envelope_step):
    """`tasks.fly_batch`, but the process dies (as a segfault would) on flight `POISON`."""
    if any(flight[:2] == POISON for flight in flights):
        os._exit(3)
    return tasks.fly_batch(flights, duration, dt, envelope_step)


class _Count:
    def __init__(self):
        self.statuses = []

    def update(self, status):
        self.statuses.append(status)


@pytest.mark.slow
def test_a_flight_that_kills_its_worker_is_one_failed_row_its_batch_mates_fly(campaign,
                                                                               tmp_path):
    from distributed import Client, LocalCluster  # noqa: PLC0415 - 0.8 s, this test only
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    pending = [(run, name) for run in range(campaign.runs) for name in campaign.scenarios]
    with dask.config.set({'distributed.scheduler.allowed-failures': 0,
                          'distributed.scheduler.worker-saturation': 1.0}):
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          host='127.0.0.1', dashboard_address='127.0.0.1:0') as cluster, \
                Client(cluster) as client:
            counts = _Count()
            dispatched = dispatch.fly_pending(
                client, campaign, str(tmp_path), pending, 0.01, counts, 2,
                runner.prepare_documents, runner.write_cases, size=len(campaign.scenarios),
                task=poisoned_batch)
    records = results.read_records(str(tmp_path), campaign.scenarios)
    keys = [(r['run'], r['scenario']) for r in records]
    assert len(keys) == len(set(keys)) == len(pending) == len(counts.statuses)
    assert sorted(keys) == sorted(pending)
    failed = [r for r in records if r['status'] == 'failed']
    assert [(r['run'], r['scenario']) for r in failed] == [POISON]
    assert 'KilledWorker' in failed[0]['cause']
    assert all(r['status'] == 'ok' for r in records if (r['run'], r['scenario']) != POISON)
    # Run 1's batch was split (a batch that shared the dying worker may have been split
    # too); its flights flew alone in quarantine, the culprit twice, the others came back ok.
    assert dispatched['split'] >= 1
    assert dispatched['tasks'] >= campaign.runs + len(campaign.scenarios) + 1
    for run in range(campaign.runs):
        assert os.path.isfile(tmp_path / 'cases' / f'case_{run:05d}.yaml')


def _worker_environ():
    names = ('MALLOC_MMAP_THRESHOLD_', 'MALLOC_TRIM_THRESHOLD_', 'OPENBLAS_NUM_THREADS')
    return {name: os.environ.get(name) for name in names}


def test_a_local_cluster_s_workers_keep_flight_sized_arrays_on_the_heap(monkeypatch):
    # What an earlier cluster of the same process leaves in its environment (Dask's Nanny
    # copies its variables there, and the environment overrides Dask's config).
    monkeypatch.setenv('MALLOC_TRIM_THRESHOLD_', '65536')
    client, cluster = runner.connect(workers=1)
    try:
        (environ,) = client.run(_worker_environ).values()
    finally:
        client.close()
        cluster.close()
    assert environ == {**runner.WORKER_MALLOC_ENVIRON, 'OPENBLAS_NUM_THREADS': '1'}
    assert int(environ['MALLOC_MMAP_THRESHOLD_']) >= 32 * 2 ** 20
    assert os.environ['MALLOC_TRIM_THRESHOLD_'] == '65536'      # this process's, restored
