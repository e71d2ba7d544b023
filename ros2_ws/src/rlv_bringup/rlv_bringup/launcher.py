"""``scripts/run_sim.sh``: run the flight on the ROS 2 node graph, one process per node.

Usage::

    scripts/run_sim.sh [--observer seso|steso] [--controller proposed|compared]
        [--scenario proposed|steso|compared] [--gains paper|theory]
        [--mode lockstep|realtime] [--duration S] [--params FILE] [--record BAG_DIR]
        [--no-record] [--summary FILE.json] [--timeseries FILE.csv] [--composed]
        [--run-dir DIR] [--replace NODE=COMMAND]... [--external NODE]... [--quiet]

What it does (docs/node-graph.md): resolves the scenario exactly as the reference loop does
(`rlv_bringup.core.scenarios.resolve`), writes the effective ROS 2 parameter file into the
run directory (default ``runs/<timestamp>/``), starts the recorder (when
``rlv_recorder.recorder_node`` imports: every run is recorded unless ``--no-record``), then
every node as its own process (``python -m <module> --ros-args -r __node:=<name>
--params-file <file>``) in a process group of its own, shows progress (simulated time,
real-time factor), waits for the end of the flight, lets every node exit on its own (or
stops it: SIGINT -> SIGTERM -> SIGKILL) and writes the summary JSON of the reference loop's
schema from the rows the monitor node collected, plus the node graph's speed and, in
real-time mode, the state-to-torque latency and the missed/late steps.

A recorded run starts no step before the recorder has matched the publisher of every
recorded topic (the plant waits for the launcher's start gate), the plant never leads the
recorder by more than a bounded window, and at the end the launcher compares, per topic,
what every node published with what the recorder wrote (``recording`` in the summary): any
difference fails the run, naming the topic.

Every phase has a bound: recorder ready, start-up (first step), flight (progress at least
every ``--stall-timeout``), end (every node exits within `END_GRACE` of the end of the
flight), and each process's exit (SIGINT -> SIGTERM -> SIGKILL). Past a bound the launcher
names the node, stops it, writes the summary with the cause and exits 1.

SIGINT / SIGTERM stop every node within 5 s, then the recorder (it closes its bag), and
leave no process behind; the summary then has
status ``interrupted`` and the simulated time reached, and ``recorder_stats.json`` of the bag
says the same. A node that dies or reports a fault ends the run with its message (naming the
missing topic) and exit code 1.

Exit status: 0 flight complete; 1 a node failed, the graph stalled or the run diverged;
2 bad input (nothing was started); 130 / 143 interrupted by SIGINT / SIGTERM.
"""
import argparse
import datetime
import importlib.util
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np
from rlv_common import topics
from rlv_common.core.params import WILDCARD
from rlv_common.node_main import EXIT_STALLED, PUBLISH_COUNTS_ENV, TEARDOWN_TIMEOUT
from rlv_common.processes import clean_zombie_shm, ManagedProcess, shm_snapshot, stop_all
import yaml

from rlv_bringup import monitor_node, replacements
from rlv_bringup.core import closed_loop, graph_nodes, scenarios, stall_diagnosis, timeseries
from rlv_bringup.core import summary as summary_mod
from rlv_bringup.core.summary import overshoot_headline

EXIT_OK = 0
CHECKED_COLUMNS = timeseries.FINITE_REQUIRED_END  # t .. torque: required finite
EXIT_RUN_FAILED = 1
EXIT_BAD_INPUT = 2
PROGRESS_TAG = 'RLV_PROGRESS'
RECORDER_MODULE = 'rlv_recorder.recorder_node'
RECORDER_READY_TIMEOUT = 30.0  # s
# s for every node to exit after the end of the flight: a node waits up to
# node_main.FLUSH_TIMEOUT (8 s) for its last messages' acknowledgements, and a node whose DDS
# teardown blocks exits by itself node_main.TEARDOWN_TIMEOUT after it finished (the exit
# guard); the margin covers the time a node takes to see the end, so the guard acts first.
END_GRACE_S = TEARDOWN_TIMEOUT + 5.0
END_GRACE = {'lockstep': END_GRACE_S, 'realtime': END_GRACE_S}
# s: real time, the others wait for steps the plant's clock never gave them (missed steps);
# after this they are stopped with SIGINT, which is normal; needing SIGTERM is a failure.
REALTIME_LINGER = 1.5
STARTUP_MARGIN = 10.0  # s past --startup-timeout: the plant's own message comes first
STALL_MARGIN = 5.0  # s past --stall-timeout: the nodes' own watchdogs report first
STOP_GRACE = (2.0, 1.5, 1.0)  # SIGINT, SIGTERM, SIGKILL waits: 4.5 s < 5 s
# After a complete flight SIGINT is the normal end of a real-time node still waiting for a
# missed step: it may flush for up to node_main.FLUSH_TIMEOUT before it exits, so only a
# node still running after that needs SIGTERM (a failure). Interrupts and failures use
# STOP_GRACE (every process gone within 5 s).
END_STOP_GRACE = (10.0, 1.5, 1.0)
RECORDER_STOP_GRACE = (30.0, 3.0, 1.0)  # the recorder drains and closes its bag first
CLOCK_DECIMATION = topics.CLOCK_DECIMATION
STALL_GRACE = 2.0  # s: > the 0.25 s watchdog period of every node, with margin for load


def node_specs(observer, mode):
    """``[(node_name, module, extra_argv, ros_params)]`` of the control graph + monitor.

    From the one node table (`topics.GRAPH_NODES`, `graph_nodes.NODE_CODE`); the observer
    executables take the observer kind as their first argument and the loop as a parameter.
    """
    specs = []
    for name in topics.GRAPH_NODES:
        loop = topics.OBSERVER_LOOPS.get(name)
        extra, params = ([observer], {'loop': loop}) if loop else ([], {})
        specs.append((name, graph_nodes.NODE_CODE[name].module, extra, params))
    return specs


def _is_error_line(line):
    """rcl's ``[ERROR]`` log lines and Python exceptions (``ValueError: ...``)."""
    return 'error' in line.lower()


def recorder_available():
    """True when the recorder node is installed (``rlv_recorder.recorder_node``)."""
    try:
        return importlib.util.find_spec(RECORDER_MODULE) is not None
    except ImportError:
        return False


def _unflatten(flat):
    nested = {}
    for key, value in flat.items():
        parts = key.split('.')
        target = nested
        for part in parts[:-1]:
            target = target.setdefault(part, {})
        target[parts[-1]] = value
    return nested


def write_params_file(path, spec, graph_params, node_extra):
    """Write the effective ROS 2 parameter file of a run.

    ``/**`` holds the shared keys (dt, use_sim_time) and the graph's (mode, duration,
    timeouts); each node's block is its block of the resolved scenario (with the law set
    by ``--controller``), exactly what the reference loop receives.
    """
    shared = dict(spec.params.get(WILDCARD, {}))
    shared.update(graph_params)
    document = {WILDCARD: {'ros__parameters': _unflatten(shared)}}
    for name, block in spec.params.items():
        if name == WILDCARD:
            continue
        own = {key: value for key, value in block.items() if key not in shared}
        own.update(node_extra.get(name, {}))
        document[name] = {'ros__parameters': _unflatten(own)}
    for name, extra in node_extra.items():
        document.setdefault(name, {'ros__parameters': _unflatten(extra)})
    with open(path, 'w', encoding='utf-8') as stream:
        yaml.safe_dump(document, stream, sort_keys=False)
    return path


def _ros_scalar(value):
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ','.join(_ros_scalar(item) for item in value) + ']'
    return str(value)


def node_argv(module, node_name, params_file, extra=(), params=None):
    """``python -m module [extra] --ros-args -r __node:=name --params-file f -p k:=v``."""
    argv = [sys.executable, '-m', module, *extra, '--ros-args', '-r', f'__node:={node_name}',
            '--params-file', params_file]
    for key, value in (params or {}).items():
        argv += ['-p', f'{key}:={_ros_scalar(value)}']
    return argv


def graph_argvs(specs, params_file, replaced=None):
    """``[(node_name, argv)]`` of the processes to start for ``specs`` (`node_specs`).

    A replaced node runs its user's command plus `replacements.ros_args`; an external node
    is left out (started elsewhere, docs/node-contract.md).
    """
    replaced = replaced or replacements.Replacements()
    argvs = []
    for name, module, extra, params in specs:
        if name in replaced.commands:
            argvs.append((name, replaced.commands[name]
                          + replacements.ros_args(name, params_file)))
        elif name not in replaced.external:
            argvs.append((name, node_argv(module, name, params_file, extra, params)))
    return argvs


class _ProgressReader(threading.Thread):
    """Reads a child's stdout: keeps the latest RLV_PROGRESS, copies other lines to a log."""

    def __init__(self, stream, log_path):
        super().__init__(daemon=True)
        self.stream = stream
        self.log_path = log_path
        self.latest = None

    def run(self):
        with open(self.log_path, 'ab') as log:
            for raw in iter(self.stream.readline, b''):
                line = raw.decode(errors='replace')
                if line.startswith(PROGRESS_TAG):
                    parts = line.split()
                    self.latest = (int(parts[1]), int(parts[2]), float(parts[3]),
                                   int(parts[4]))
                else:
                    log.write(raw)
                    log.flush()


class Interrupted(Exception):
    """SIGINT or SIGTERM reached the launcher."""

    def __init__(self, signum):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class GraphRun:
    """One run of the node graph: processes, progress, faults, outputs."""

    def __init__(self, args, spec):
        self.args = args
        self.spec = spec
        self.run_dir = os.path.abspath(args.run_dir or default_run_dir())
        self.log_dir = os.path.join(self.run_dir, 'logs')
        os.makedirs(self.log_dir, exist_ok=True)
        self.procs = []
        self.progress = None
        self.failure = None
        self.other_failures = []
        self.wall = None
        self._interrupt = None
        self._shm_before = shm_snapshot()
        # Files that only pass information between the launcher and its nodes.
        self.control_dir = tempfile.mkdtemp(prefix='rlv-run-')
        self.counts_dir = os.path.join(self.control_dir, 'published')
        os.makedirs(self.counts_dir)
        self.gate_file = os.path.join(self.control_dir, 'start.gate')
        self.matched_file = os.path.join(self.control_dir, 'recorder.matched.json')
        self.times = {'launch': time.monotonic()}
        self._last_line = None
        self._last_print = 0.0

    # -- signals ----------------------------------------------------------------------------
    def install_signal_handlers(self):
        def handler(signum, _frame):
            self._interrupt = signum
        signal.signal(signal.SIGINT, handler)
        signal.signal(signal.SIGTERM, handler)

    def _check_interrupt(self):
        if self._interrupt is not None:
            raise Interrupted(self._interrupt)

    # -- processes --------------------------------------------------------------------------
    def _start(self, name, argv, capture_progress=False):
        log_path = os.path.join(self.log_dir, f'{name}.log')
        with open(log_path, 'wb') as log:
            stdout = subprocess.PIPE if capture_progress else log
            proc = ManagedProcess(name, argv, stdout=stdout, stderr=log)
        if capture_progress:
            self.progress = _ProgressReader(proc.popen.stdout, log_path)
            self.progress.start()
        self.procs.append(proc)
        return proc

    def _error_lines(self, proc, count=3):
        path = os.path.join(self.log_dir, f'{proc.name}.log')
        try:
            with open(path, encoding='utf-8', errors='replace') as stream:
                lines = [line.strip() for line in stream if _is_error_line(line)]
        except OSError:
            return ''
        return ' | '.join(lines[-count:])

    def start_recorder(self, bag_dir):
        ready = os.path.join(self.control_dir, 'recorder.ready')
        log_time = 'sim' if self.args.mode == 'lockstep' else 'wall'
        argv = [sys.executable, '-m', RECORDER_MODULE, bag_dir, '--ready-file', ready,
                '--log-time', log_time, '--matched-file', self.matched_file,
                '--progress-topic', topics.RECORDER_PROGRESS,
                '--ros-args', '-r', f'__node:={topics.RECORDER}']
        proc = self._start(topics.RECORDER, argv)
        deadline = time.monotonic() + RECORDER_READY_TIMEOUT
        while not os.path.exists(ready):
            self._check_interrupt()
            if proc.poll() is not None:
                raise RuntimeError(f'the recorder exited with code {proc.returncode} before '
                                   f'it was ready: {self._error_lines(proc)}')
            if time.monotonic() > deadline:
                raise RuntimeError(f'the recorder was not ready after '
                                   f'{RECORDER_READY_TIMEOUT:g} s')
            time.sleep(0.05)
        return proc

    def unmatched_topics(self):
        """Recorded topics whose publisher the recorder's subscription has not matched yet."""
        try:
            with open(self.matched_file, encoding='utf-8') as stream:
                matched = json.load(stream)
        except (OSError, ValueError):
            matched = {}
        return [info.name for info in topics.TOPICS if matched.get(info.name, 0) < 1]

    def open_start_gate(self):
        """Wait until the recorder matched every publisher, then let the plant run step 0."""
        deadline = time.monotonic() + self.args.startup_timeout
        while self.unmatched_topics():
            self._check_interrupt()
            self._check_processes()
            if self.failure:
                return
            if time.monotonic() > deadline:
                self.failure = (f'start-up: after {self.args.startup_timeout:g} s the recorder '
                                'had not matched the publishers of '
                                + ', '.join(self.unmatched_topics()))
                return
            time.sleep(0.05)
        with open(self.gate_file, 'w', encoding='utf-8'):
            pass
        self.times['gate'] = time.monotonic()

    def start_graph(self, params_file):
        os.environ[PUBLISH_COUNTS_ENV] = self.counts_dir
        self.times['graph_started'] = time.monotonic()
        if self.args.composed:
            argv = [sys.executable, '-m', 'rlv_bringup.composed', '--observer',
                    self.spec.observer, '--ros-args', '--params-file', params_file]
            self._start('composed', argv, capture_progress=True)
            return
        specs = node_specs(self.spec.observer, self.args.mode)
        for name, argv in graph_argvs(specs, params_file, self.args.replacements):
            self._start(name, argv, capture_progress=(name == topics.MONITOR))

    # -- the run ----------------------------------------------------------------------------
    def _graph(self):
        return [proc for proc in self.procs if proc.name != topics.RECORDER]

    def _check_processes(self):
        """Set `failure` when a process failed (or the recorder ended before the end)."""
        for proc in self.procs:
            code = proc.poll()
            if code not in (None, 0):
                self.failure, *self.other_failures = self._describe_failures(proc, code)
                return
            if code == 0 and proc.name == topics.RECORDER:
                self.failure = 'the recorder exited before the end of the flight'
                return

    def _rows(self):
        latest = self.progress.latest if self.progress is not None else None
        if latest is None:
            return 0, None
        rows, steps, _wall, received = latest
        return (received if self.args.mode == 'realtime' else rows), steps

    def wait(self):
        """Wait for the start, the flight and the end; sets `failure` past any bound."""
        try:
            self._wait()
        finally:
            self._flight_wall()

    def _wait(self):
        args = self.args
        started_at = time.monotonic()
        startup_bound = args.startup_timeout + STARTUP_MARGIN
        stall_bound = args.stall_timeout + STALL_MARGIN
        last_rows, last_change = -1, started_at
        while True:
            self._check_interrupt()
            time.sleep(0.05)
            now = time.monotonic()
            self._check_processes()
            if self.failure:
                return
            graph = self._graph()
            if all(proc.poll() == 0 for proc in graph):
                break
            rows, steps = self._rows()
            if rows != last_rows:
                last_rows, last_change = rows, now
                if rows > 0 and 'first_step' not in self.times:
                    self.times['first_step'] = now
            flight_over = (steps is not None and rows >= steps) or graph[0].poll() == 0
            if flight_over and 'end' not in self.times:
                self.times['end'] = now
            if 'end' in self.times:
                if args.mode == 'realtime' and graph[0].poll() == 0 and \
                        now - self.times['end'] > REALTIME_LINGER:
                    break
                if now - self.times['end'] > END_GRACE[args.mode]:
                    running = [proc.name for proc in graph if proc.poll() is None]
                    self.failure = (f'end: node {", ".join(running)} did not exit within '
                                    f'{END_GRACE[args.mode]:g} s of the end of the flight')
                    return
            elif 'first_step' not in self.times:
                if now - started_at > startup_bound:
                    self.failure = (f'start-up: no step after {startup_bound:g} s; nodes '
                                    f'still starting: {self._running_names(graph)}')
                    return
            elif now - last_change > stall_bound:
                self.failure = (f'flight: no progress for {stall_bound:g} s at step {rows}; '
                                f'nodes running: {self._running_names(graph)}')
                return
            if not args.quiet:
                self._print_progress()
        self.times['exited'] = time.monotonic()
        if self.progress is not None:
            self.progress.join(timeout=2.0)
        if not args.quiet:
            self._print_progress()

    def _flight_wall(self):
        args = self.args
        latest = self.progress.latest if self.progress is not None else None
        # The flight's own wall time: the monitor's, from the first row to the last; in real
        # time the plant's (rows may stay incomplete, the monitor then never reaches 100 %).
        self.wall = latest[2] if latest and latest[2] > 0 else float('nan')
        if args.mode == 'realtime':
            self.wall = self.realtime_report().get('flight_wall_s', self.wall)

    def realtime_report(self):
        """The plant's real-time report (latency, deadlines, flight wall), {} if none."""
        path = os.path.join(self.control_dir, 'latency.json')
        try:
            with open(path, encoding='utf-8') as stream:
                return json.load(stream)
        except (OSError, ValueError):
            return {}

    @staticmethod
    def _running_names(procs):
        return ', '.join(proc.name for proc in procs if proc.poll() is None) or 'none'

    def timing(self):
        """Start-up, flight and shut-down wall times [s] of the run (None when not reached)."""
        times = self.times
        start = times.get('gate', times.get('launch'))

        def between(a, b):
            return round(times[b] - times[a], 3) if a in times and b in times else None
        return {
            'startup_s': between('launch', 'first_step'),
            'startup_after_recorder_matched_s': (round(times['first_step'] - start, 3)
                                                 if 'first_step' in times and 'gate' in times
                                                 else None),
            'recorder_matched_after_s': between('graph_started', 'gate'),
            'flight_wall_s': self.wall,
            'shutdown_s': between('end', 'stopped'),
            'total_s': between('launch', 'stopped'),
        }

    def _print_progress(self):
        if self.progress is None or self.progress.latest is None:
            line = 'run_sim: waiting for the graph to start ...'
        else:
            rows, steps, wall, received = self.progress.latest
            if self.args.mode == 'realtime':
                rows = received  # rows may stay incomplete in real time (missed steps)
            t_sim = rows * self.spec.dt
            rtf = t_sim / wall if wall > 0 else math.inf
            line = (f'run_sim: t = {t_sim:8.2f} s / {steps * self.spec.dt:g} s '
                    f'({100.0 * rows / steps:5.1f} %)  wall {wall:7.1f} s  RTF {rtf:6.2f}x')
            key = (rows, steps)
            if key == self._last_line or (time.monotonic() - self._last_print < 2.0
                                          and rows < steps):
                return
            self._last_line, self._last_print = key, time.monotonic()
            print(line, file=sys.stderr, flush=True)
            return
        if self._last_line is None:
            self._last_line, self._last_print = (), time.monotonic()
            print(line, file=sys.stderr, flush=True)

    def _describe_failures(self, first, code):
        """The first failure, and after a stall the others' too (they name what they miss).

        Every node's stall watchdog fires within about one period of the others, and the
        node that waits for the missing topic (often not the first to fail) names it.
        """
        failed = {first.name: self._describe_failure(first, code)}
        deadline = time.monotonic() + (STALL_GRACE if code == EXIT_STALLED else 0.0)
        while time.monotonic() < deadline:
            time.sleep(0.05)
            for proc in self.procs:
                other = proc.poll()
                if other not in (None, 0) and proc.name not in failed:
                    failed[proc.name] = self._describe_failure(proc, other)
        return list(failed.values())

    def _describe_failure(self, proc, code):
        how = f'was killed by {signal.Signals(-code).name}' if code < 0 else \
            f'exited with code {code}'
        published = topics.published_by(proc.name)
        if proc.name == 'composed':
            published = ()
        message = f'node {proc.name} {how}'
        if published:
            message += f'; its topics are missing: {", ".join(published)}'
        detail = self._error_lines(proc)
        if detail:
            message += f'; it reported: {detail}'
        return message

    def stop(self):
        """Stop every process: the graph first, then the recorder (it drains what is left).

        A graph node that needed a signal after a complete flight is a failure, named.
        """
        graph = self._graph()
        recorder = [proc for proc in self.procs if proc.name == topics.RECORDER]
        running = [proc.name for proc in graph if proc.poll() is None]
        normal_end = self._interrupt is None and not self.failure
        killed = stop_all(graph, END_STOP_GRACE if normal_end else STOP_GRACE)
        killed += stop_all(recorder, RECORDER_STOP_GRACE)
        if recorder and recorder[0].stopped_by not in (None, 'SIGINT') and not self.failure:
            self.failure = (f'the recorder did not exit within {RECORDER_STOP_GRACE[0]:g} s '
                            f'of SIGINT (stopped by {recorder[0].stopped_by})')
        self.times['stopped'] = time.monotonic()
        if killed or any(proc.returncode == -signal.SIGKILL for proc in self.procs):
            # Only files that appeared during this run and whose owner is provably dead.
            clean_zombie_shm(self._shm_before)
        how = {proc.name: proc.stopped_by for proc in graph if proc.name in running}
        if running and self.failure:
            self.failure += '; stopped: ' + ', '.join(f'{name} by {sig}'
                                                      for name, sig in how.items())
        elif any(sig not in (None, 'SIGINT') for sig in how.values()):
            self.failure = 'end: ' + ', '.join(f'node {name} did not exit on SIGINT (stopped '
                                               f'by {sig})' for name, sig in how.items()
                                               if sig != 'SIGINT')
        return killed

    def cleanup(self):
        """Remove the launcher's control files (gate, matched topics, publish counts)."""
        os.environ.pop(PUBLISH_COUNTS_ENV, None)
        shutil.rmtree(self.control_dir, ignore_errors=True)

    def published_counts(self):
        """``({topic: published}, [nodes without a report])`` summed over every node."""
        counts, missing = {}, []
        # A replaced or external node is not ours: it reports no counts (docs/node-contract.md).
        names = ['composed'] if self.args.composed else \
            [name for name, *_ in node_specs(self.spec.observer, self.args.mode)
             if name not in self.args.replacements.labels()]
        reports = {}
        for entry in os.listdir(self.counts_dir):
            if entry.endswith('.json'):
                with open(os.path.join(self.counts_dir, entry), encoding='utf-8') as stream:
                    reports[entry[:-5]] = json.load(stream)
        if not self.args.composed:
            missing = [name for name in names if name not in reports]
        elif not reports:
            missing = names
        for report in reports.values():
            for topic, count in report.items():
                counts[topic] = counts.get(topic, 0) + count
        return counts, missing


def default_run_dir():
    """``runs/<timestamp>`` under the repository (RLV_ROOT) or the current directory."""
    root = os.environ.get('RLV_ROOT', os.getcwd())
    stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    return os.path.join(root, 'runs', f'{stamp}-{os.getpid()}')


def load_rows(path):
    """The monitor's rows as a `TimeSeries` (STANDARD_COLUMNS)."""
    rows = np.load(path)
    series = timeseries.TimeSeries(capacity=max(len(rows), 1))
    for row in rows:
        series.append_array(row)
    return series


def check_divergence(series, skip_incomplete=False):
    """Status of a complete run as the reference loop decides it (its per-row check).

    Returns ``(status, message, rows_kept)``: the reference stops after the first row that
    fails `ClosedLoop.check` (the row itself is kept), so the node graph's series is cut the
    same way. ``skip_incomplete`` (real time): rows with a missing message (NaN in the
    checked columns) are not judged, they are counted by the caller.
    """
    data = series.to_array()
    for index, row in enumerate(data):
        if skip_incomplete and np.isnan(row[:CHECKED_COLUMNS]).any():
            continue
        try:
            closed_loop.check_row(row)
        except closed_loop.DivergenceError as err:
            return 'diverged', str(err), index + 1
    return 'ok', '', len(data)


def clock_decimation(args, bag_dir):
    """Steps between two /clock messages: ``--clock-decimation``, else 1 when recording.

    A recorded run keeps /clock at every step so that the bag holds the simulated time of
    every step (docs/node-graph.md, "Simulated time and /clock").
    """
    if args.clock_decimation is not None:
        return args.clock_decimation
    return 1 if bag_dir else CLOCK_DECIMATION


def build_parser():
    parser = argparse.ArgumentParser(
        prog='run_sim.sh', description='Run the RLV re-entry flight on the ROS 2 node graph '
        '(one process per node, lockstep on simulated time or real time at 1/dt).')
    parser.add_argument('--scenario', default=scenarios.DEFAULT_SCENARIO,
                        help='proposed | steso | compared | linear (default %(default)s)')
    parser.add_argument('--observer', default=None, help='override: seso | steso')
    parser.add_argument('--controller', default=None,
                        help='override: proposed | compared | linear')
    parser.add_argument('--gains', default=None,
                        help='paper | theory | conditions (default paper)')
    parser.add_argument('--mode', choices=('lockstep', 'realtime'), default='lockstep')
    parser.add_argument('--duration', type=float, default=None,
                        help='simulated time [s] (default %g)' % scenarios.DEFAULT_DURATION_S)
    parser.add_argument('--profile', default=None,
                        help='realism overlay on the parameter file: paper (default) or '
                             'realistic (docs/realism.md)')
    parser.add_argument('--params', default=None, help='ROS 2 parameter file')
    parser.add_argument('--record', default=None, metavar='BAG_DIR',
                        help='record every topic into this rosbag2 directory')
    parser.add_argument('--no-record', action='store_true', help='do not record')
    parser.add_argument('--summary', default=None, help='summary JSON (default in run dir)')
    parser.add_argument('--timeseries', default=None, help='per-step CSV')
    parser.add_argument('--composed', action='store_true',
                        help='all nodes in one process (EventsExecutor)')
    parser.add_argument('--run-dir', default=None, help='logs, parameters, default outputs')
    parser.add_argument('--stall-timeout', type=float, default=10.0,
                        help='lockstep: seconds without progress before the run fails')
    parser.add_argument('--startup-timeout', type=float, default=60.0,
                        help='seconds for every node to come up')
    parser.add_argument('--clock-decimation', type=int, default=None, metavar='N',
                        help='publish /clock every N steps (default %d; 1 when recording, '
                        'so that the bag has the time of every step)' % CLOCK_DECIMATION)
    parser.add_argument('--codec', choices=('struct', 'rclpy'), default='struct',
                        help='message (de)serialisation in the nodes: raw CDR with struct '
                        '(default) or rclpy message objects (diagnostic)')
    parser.add_argument('--replace', action='append', default=[], metavar='NODE=COMMAND',
                        help='start COMMAND (split like a shell) instead of node NODE, with '
                        '--ros-args --params-file FILE -r __node:=NODE appended '
                        '(docs/node-contract.md; repeatable)')
    parser.add_argument('--external', action='append', default=[], metavar='NODE',
                        help='start nothing for NODE: wait for a node of that name started '
                        'elsewhere; prints the command line to use (repeatable)')
    parser.add_argument('--quiet', action='store_true', help='no progress lines')
    return parser


def _error(message):
    print(f'run_sim: error: {message}', file=sys.stderr, flush=True)


def resolve_recording(args, run_dir):
    """Bag directory to record into, or None; raises ValueError when --record is impossible."""
    if args.record and args.no_record:
        raise ValueError('--record and --no-record exclude each other')
    available = recorder_available()
    if args.record:
        if not available:
            raise ValueError(f'--record needs the recorder node ({RECORDER_MODULE}), which '
                             'is not installed')
        if os.path.exists(args.record):
            raise ValueError(f'--record {args.record}: already exists; name a new directory '
                             '(a bag is never overwritten)')
        return os.path.abspath(args.record)
    if args.no_record or not available:
        return None
    return os.path.join(run_dir, 'bag')


def main(argv=None):
    """Entry point; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        spec = scenarios.resolve(args.scenario, args.gains, args.observer, args.controller,
                                 args.params, args.duration,
                                 profile=args.profile)
        if not (args.stall_timeout > 0 and args.startup_timeout > 0):
            raise ValueError('--stall-timeout and --startup-timeout must be > 0')
        if args.clock_decimation is not None and args.clock_decimation < 1:
            raise ValueError(f'--clock-decimation must be >= 1, got {args.clock_decimation}')
        args.replacements = replacements.parse(args.replace, args.external)
        if args.replacements and args.composed:
            raise ValueError('--replace / --external need separate processes, not --composed')
    except (ValueError, OSError) as err:
        _error(str(err))
        return EXIT_BAD_INPUT
    run = GraphRun(args, spec)
    try:
        bag_dir = resolve_recording(args, run.run_dir)
    except ValueError as err:
        _error(str(err))
        return EXIT_BAD_INPUT
    run.install_signal_handlers()
    return execute(run, bag_dir)


def execute(run, bag_dir):
    """Start, wait, stop and report one run; returns the exit status."""
    try:
        return _execute(run, bag_dir)
    finally:
        run.cleanup()


def _execute(run, bag_dir):
    args, spec = run.args, run.spec
    rows_path = os.path.join(run.control_dir, 'rows.npy')
    latency_path = os.path.join(run.control_dir, 'latency.json')
    expected = [name for name in topics.CONTROL_NODES[1:]] + [topics.MONITOR]
    if bag_dir:
        expected.append(topics.RECORDER)
    graph_params = {'mode': args.mode, 'duration': spec.duration_s,
                    'stall_timeout': args.stall_timeout,
                    'startup_timeout': args.startup_timeout, 'codec': args.codec}
    plant_extra = {'expected_nodes': expected, 'latency_report': latency_path,
                   'flow_control_topic': topics.MONITOR_PROGRESS,
                   'clock_decimation': clock_decimation(args, bag_dir)}
    if bag_dir:
        plant_extra.update({'start_gate_file': run.gate_file,
                            'recorder_progress_topic': topics.RECORDER_PROGRESS})
    node_extra = {topics.PLANT: plant_extra, topics.MONITOR: {'output': rows_path}}
    params_file = write_params_file(os.path.join(run.run_dir, 'params.yaml'), spec,
                                    graph_params, node_extra)
    code = EXIT_OK
    _announce(args, params_file)
    interrupted = None
    try:
        if bag_dir:
            run.start_recorder(bag_dir)
        run.start_graph(params_file)
        if bag_dir:
            run.open_start_gate()
        if not run.failure:
            run.wait()
    except Interrupted as err:
        interrupted = err
    except RuntimeError as err:
        run.failure = str(err)
    finally:
        run.stop()
    if interrupted is not None:
        return report_interrupted(run, rows_path, bag_dir, interrupted)
    recording = compare_recording(run, bag_dir) if bag_dir else None
    if recording and recording['differences'] and not run.failure:
        first = recording['differences'][0]
        run.failure = (f'recording incomplete: {first["topic"]}: published '
                       f'{first["published"]}, written {first["written"]}'
                       + (f' (and {len(recording["differences"]) - 1} more topics)'
                          if len(recording['differences']) > 1 else ''))
    if run.failure:
        stalled_at = diagnose_stall(rows_path, spec)
        run.failure = replacements.blame([run.failure, *run.other_failures,
                                          *([stalled_at] if stalled_at else [])],
                                         args.replacements)
        if stalled_at and stalled_at not in run.failure:
            run.failure += '; ' + stalled_at
        _error(run.failure)
        code = EXIT_RUN_FAILED
    return report(run, rows_path, latency_path, bag_dir, code, recording)


def diagnose_stall(rows_path, spec):
    """The node the graph waited for when it stopped short (`core.stall_diagnosis`), or None.

    Read from the rows the monitor saved when it was stopped; None when the flight is
    complete or the monitor saved nothing.
    """
    if not os.path.exists(rows_path):
        return None
    try:
        rows = np.load(rows_path)
    except (OSError, ValueError):
        return None
    columns = dict(monitor_node.VECTOR_COLUMNS)
    columns[topics.ODOMETRY] = timeseries.POSITION_COLUMNS + timeseries.VELOCITY_COLUMNS
    diagnosis = stall_diagnosis.first_missing_output(rows, columns, spec.steps,
                                                     monitor_node.NAN_ALLOWED)
    return stall_diagnosis.describe(diagnosis, spec.dt) if diagnosis else None


def _announce(args, params_file):
    """Print the ROS domain (and how to start the external nodes) before anything starts."""
    lines = replacements.external_instructions(args.replacements, params_file, os.environ,
                                               args.startup_timeout)
    if lines or not args.quiet:
        lines.insert(0, ' '.join(replacements.dds_environment(os.environ)))
    for line in lines:
        print(f'run_sim: {line}', file=sys.stderr, flush=True)


def compare_recording(run, bag_dir):
    """Per topic: published (every node's own count) against written (the recorder's)."""
    stats_path = os.path.join(bag_dir, 'recorder_stats.json')
    try:
        with open(stats_path, encoding='utf-8') as stream:
            written = json.load(stream).get('written', {})
    except (OSError, ValueError):
        return {'complete': False, 'differences': [], 'topics': {},
                'error': f'no readable {stats_path}'}
    published, missing = run.published_counts()
    published = {name: count for name, count in published.items() if recorded_topic(name)}
    names = sorted(set(published) | set(written))
    table = {name: {'published': published.get(name), 'written': written.get(name, 0)}
             for name in names}
    differences = [{'topic': name, **row} for name, row in table.items()
                   if row['published'] is not None and row['published'] != row['written']]
    uncounted = replacements.published_topics(run.args.replacements)
    differences += [{'topic': name, **row} for name, row in table.items()
                    if row['published'] is None and not missing and name not in uncounted]
    if missing and not run.failure:
        run.failure = f'no publish counts from node {", ".join(missing)}'
    return {'complete': not differences and not missing, 'differences': differences,
            'nodes_without_counts': missing, 'topics': table}


def recorded_topic(name):
    """True for the topics the recorder records by default (/clock and /rlv/...)."""
    return name == topics.CLOCK or name.startswith('/rlv/')


def _sim_time_reached(run):
    latest = run.progress.latest if run.progress is not None else None
    return (latest[0] * run.spec.dt) if latest else 0.0


def report_interrupted(run, rows_path, bag_dir, err):
    """Summary (status ``interrupted``, the time reached) and a note in the bag's stats."""
    args, spec = run.args, run.spec
    reached = _sim_time_reached(run)
    message = (f'interrupted by {err} at t = {reached:.2f} s of {spec.duration_s:g} s')
    _error(f'{message}; every process was stopped')
    if bag_dir:
        mark_bag_interrupted(bag_dir, message, reached, spec.duration_s)
    summary = None
    if os.path.exists(rows_path):
        try:
            series = load_rows(rows_path)
            if len(series):
                summary = summary_mod.summarize(series, spec.as_dict(), run.wall or math.nan,
                                                status='interrupted', message=message)
        except (ValueError, IndexError):
            summary = None
    if summary is None:
        summary = {'status': 'interrupted', 'message': message,
                   'scenario': summary_mod.json_safe(spec.as_dict()),
                   'duration_s': spec.duration_s}
    summary['sim_time_reached_s'] = reached
    summary['node_graph'] = _graph_block(run, bag_dir, None)
    summary_path = args.summary or os.path.join(run.run_dir, 'summary.json')
    summary_mod.write_summary(summary_mod.json_safe(summary), summary_path)
    if not args.quiet:
        print(f'run_sim: interrupted; summary {summary_path}', file=sys.stderr)
    return 128 + err.signum


def mark_bag_interrupted(bag_dir, message, reached, duration):
    """Say in ``recorder_stats.json`` (printed by bag_info) that the flight was cut short."""
    path = os.path.join(bag_dir, 'recorder_stats.json')
    try:
        with open(path, encoding='utf-8') as stream:
            stats = json.load(stream)
    except (OSError, ValueError):
        return
    stats['status'] = f'{stats.get("status", "unknown")}, run {message}'
    stats['run'] = {'status': 'interrupted', 'sim_time_reached_s': reached,
                    'duration_s': duration}
    with open(path + '.tmp', 'w', encoding='utf-8') as stream:
        json.dump(stats, stream, indent=2, sort_keys=True)
    os.replace(path + '.tmp', path)


def _graph_block(run, bag_dir, steps):
    args, spec = run.args, run.spec
    wall = run.wall
    return {
        'mode': args.mode, 'composed': bool(args.composed),
        'processes': 1 if args.composed else len(node_specs(spec.observer, args.mode))
        - len(args.replacements.external),
        'recorded_to': bag_dir, 'run_dir': run.run_dir, 'steps': steps,
        'steps_per_s': steps / wall if steps and wall and wall > 0 else None,
        'timing': run.timing(),
        'clock_decimation': clock_decimation(args, bag_dir), 'codec': args.codec,
        'replaced_nodes': args.replacements.labels(),
    }


def report(run, rows_path, latency_path, bag_dir, code, recording=None):
    """Write the summary (and CSV) from the monitor's rows; returns the exit status."""
    args, spec = run.args, run.spec
    if not os.path.exists(rows_path):
        _error('the monitor wrote no rows; no summary')
        return code or EXIT_RUN_FAILED
    series = load_rows(rows_path)
    realtime = args.mode == 'realtime'
    status, message, keep = check_divergence(series, skip_incomplete=realtime)
    if code != EXIT_OK:
        status, message = 'error', run.failure
    elif status != 'ok':
        code = EXIT_RUN_FAILED
    if keep < len(series):
        series = _truncate(series, keep)
    wall = run.wall if run.wall is not None else float('nan')
    summary = summary_mod.summarize(series, spec.as_dict(), wall, status=status,
                                    message=message or None)
    steps = len(series)
    summary['node_graph'] = _graph_block(run, bag_dir, steps)
    if recording is not None:
        summary['recording'] = recording
    if args.mode == 'realtime' and os.path.exists(latency_path):
        with open(latency_path, encoding='utf-8') as stream:
            summary['realtime'] = json.load(stream)
        incomplete = int(np.isnan(series.to_array()[:, :CHECKED_COLUMNS]).any(axis=1).sum())
        summary['realtime']['incomplete_rows'] = incomplete
    summary_path = args.summary or os.path.join(run.run_dir, 'summary.json')
    for path in (summary_path, args.timeseries):
        if path and os.path.dirname(os.path.abspath(path)):
            os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    summary_mod.write_summary(summary_mod.json_safe(summary), summary_path)
    if args.timeseries:
        series.to_csv(args.timeseries)
    if not args.quiet:
        print_headline(summary, summary_path, args.timeseries, bag_dir, run.run_dir)
    return code


def _axes(block, fmt='{:.4g}'):
    if not block:
        return 'n/a'
    return ', '.join(f'{key} {fmt.format(value) if value is not None else "n/a"}'
                     for key, value in block.items())


def print_headline(summary, summary_path, timeseries, bag_dir, run_dir, stream=None):
    """The run's headline figures (Table 4 row, convergence, torque, speed, files)."""
    stream = stream or sys.stderr
    graph = summary['node_graph']
    timing = graph['timing']
    torque = summary.get('torque') or {}
    conv = summary.get('convergence_time_s') or {}
    lines = [
        f"run_sim: {summary['status']}" + (f": {summary['message']}"
                                           if summary.get('message') else ''),
        f"  max |attitude error| [deg] (Table 4): "
        f"{_axes(summary.get('max_abs_attitude_error_deg'))}",
        f"  after convergence [deg]: "
        f"{_axes(summary.get('max_abs_attitude_error_after_convergence_deg'))}",
        f"  convergence time [s]: outer {_fmt_s(conv.get('outer'))}, inner "
        f"{_fmt_s(conv.get('inner'))}",
        f"  {overshoot_headline(summary)}",
        f"  peak |torque| [N m]: {_axes(summary.get('max_abs_torque_Nm'))}; "
        f"demand/limit {_axes(torque.get('demand_over_limit'), '{:.3g}')}",
        f"  speed: {graph['steps']} steps, flight {_fmt_s(timing['flight_wall_s'])} wall "
        f"(RTF {summary.get('real_time_factor') or 0:.2f}x); start-up "
        f"{_fmt_s(timing['startup_s'])}, shut-down {_fmt_s(timing['shutdown_s'])}",
    ]
    if 'realtime' in summary:
        rt = summary['realtime']
        latency = rt['latency']
        lines.append(f"  state-to-torque latency median {latency['median_ms']} ms, p99 "
                     f"{latency['p99_ms']} ms, max {latency['max_ms']} ms; missed "
                     f"{rt['missed_count']}, late {rt['late_count']} steps")
    recording = summary.get('recording')
    if recording:
        verdict = 'every published message written' if recording['complete'] else \
            'INCOMPLETE'
        lines.append(f"  recording: {verdict} ({len(recording['topics'])} topics)")
    lines.append(f'  files: summary {summary_path}; run folder {run_dir}'
                 + (f'; bag {bag_dir}' if bag_dir else '')
                 + (f'; time series {timeseries}' if timeseries else ''))
    print('\n'.join(lines), file=stream, flush=True)


def _fmt_s(value):
    return 'n/a' if value is None or not math.isfinite(value) else f'{value:.2f} s'


def _truncate(series, rows):
    data = series.to_array()[:rows]
    out = timeseries.TimeSeries(series.columns, capacity=max(rows, 1))
    for row in data:
        out.append_array(row)
    return out


if __name__ == '__main__':
    sys.exit(main())
