"""Shared pieces of the campaign tests: a small campaign file, the CLI, a real Dask cluster."""
import json
import os
import signal
import subprocess
import sys
import time

from distributed import Client
import pyarrow.parquet as pq
from rlv_campaign import results
import yaml

REPO_ROOT_CAMPAIGN = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLI = [sys.executable, '-m', 'rlv_campaign.cli']
TIMEOUT_S = 300
# A handful of dispersions touching plant, atmosphere, initial state, disturbance, actuator.
SMALL_DISPERSIONS = [
    {'key': 'rlv_plant.uncertainty.inertia_scale[1]', 'distribution': 'normal',
     'mean': 1.0, 'sigma': 0.1},
    {'key': 'rlv_plant.atmosphere.density_scale', 'distribution': 'uniform',
     'bounds': [0.9, 1.1]},
    {'key': 'rlv_plant.initial.attitude_deg[1]', 'distribution': 'normal', 'mean': 0.0,
     'sigma': 0.5, 'apply': 'add'},
    {'key': 'rlv_plant.disturbance.phase[2]', 'distribution': 'uniform',
     'bounds': [0.0, 6.283185307179586]},
    {'key': 'actuator.torque_limit_scale', 'distribution': 'list', 'values': [0.9, 1.0, 1.1]},
]


def write_campaign(path, runs=3, duration=2.0, seed=7, dispersions=None, **extra):
    """A small campaign file over the paper's gain set."""
    document = {'base': 'paper', 'scenarios': ['proposed', 'steso', 'compared'],
                'runs': runs, 'seed': seed, 'duration': duration, 'retain_worst': 1,
                'envelope_step': 0.5,
                'dispersions': SMALL_DISPERSIONS if dispersions is None else dispersions}
    document.update(extra)
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return path


def run_cli(*args, timeout=TIMEOUT_S):
    """The campaign CLI in a child process."""
    return subprocess.run(CLI + [str(a) for a in args], capture_output=True, text=True,
                          timeout=timeout)


def read_rows(out_dir):
    """results.parquet as a list of dicts."""
    return pq.read_table(os.path.join(out_dir, 'results.parquet')).to_pylist()


def comparable(rows):
    """Rows without the columns that differ between identical flights (wall clock, worker)."""
    return [{k: v for k, v in row.items() if k not in results.NONDETERMINISTIC_COLUMNS}
            for row in rows]


def wait_for(predicate, timeout, period=0.05):
    """Poll ``predicate`` until true; False after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(period)
    return False


def count_records(out_dir):
    """Number of finished (run, scenario) records on disk."""
    return len(results.completed_keys(str(out_dir)))


class DaskCluster:
    """A real ``dask scheduler`` and ``dask worker`` processes on 127.0.0.1 from the venv."""

    def __init__(self, directory, workers=2):
        self.directory = directory
        self.scheduler_file = os.path.join(directory, 'scheduler.json')
        self.processes = []
        self.scheduler = self._start(
            [sys.executable, '-m', 'distributed.cli.dask_scheduler', '--host', '127.0.0.1',
             '--port', '0', '--no-dashboard', '--scheduler-file', self.scheduler_file],
            'scheduler')
        if not wait_for(lambda: os.path.isfile(self.scheduler_file), 120, 0.2):
            self.stop()
            raise RuntimeError('dask scheduler did not write its scheduler file')
        with open(self.scheduler_file, encoding='utf-8') as stream:
            self.address = json.load(stream)['address']
        self.workers = [self.start_worker(f'w{i}') for i in range(workers)]
        self.wait_for_workers(workers)

    def _start(self, argv, name):
        log = open(os.path.join(self.directory, f'{name}.log'), 'w', encoding='utf-8')
        process = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT,
                                   start_new_session=True)
        log.close()
        self.processes.append(process)
        return process

    def start_worker(self, name):
        """One single-threaded worker without a nanny (so killing it kills the worker)."""
        return self._start([sys.executable, '-m', 'distributed.cli.dask_worker', self.address,
                            '--host', '127.0.0.1', '--nthreads', '1', '--no-nanny',
                            '--no-dashboard', '--name', name, '--death-timeout', '60'], name)

    def worker_addresses(self):
        """Addresses of the workers the scheduler knows."""
        with Client(self.address, timeout='30s') as client:
            return sorted(client.scheduler_info()['workers'])

    def wait_for_workers(self, count, timeout=180):
        """Block until ``count`` workers are registered."""
        with Client(self.address, timeout='30s') as client:
            client.wait_for_workers(count, timeout=timeout)

    def kill(self, process):
        """SIGKILL one process (a worker dies without saying goodbye)."""
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=30)

    def stop(self):
        """Terminate every process this cluster started."""
        for process in reversed(self.processes):
            if process.poll() is None:
                process.terminate()
        for process in self.processes:
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=10)
