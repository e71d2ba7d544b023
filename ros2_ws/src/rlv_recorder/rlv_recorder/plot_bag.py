"""scripts/plot_bag.sh BAG [--out DIR] [--prefix NS]: the standard figures of a recorded run.

Builds a `TimeSeries` from the bag (`bag_timeseries.bag_to_timeseries`) and calls
rlv_bringup's `plots.plot_run` (Figs. 4-9 of the paper and the observer figures), and writes
``summary.json`` (`rlv_bringup.core.summary.summarize`) and ``timeseries.csv`` beside them.
"""
import argparse
import json
import os
import sys

import numpy as np

from .core import bag_reader


def plot_bag(bag, out_dir, prefix='', label=None, torque_limit=None):
    """Write the figures, summary.json and timeseries.csv; returns the list of files."""
    from rlv_bringup.core import plots, summary
    from .bag_timeseries import bag_to_timeseries
    reader = bag_reader.BagReader(bag)
    series = bag_to_timeseries(reader, prefix=prefix)
    if len(series) == 0:
        raise bag_reader.BagError(f'bag {bag} holds no {prefix}/rlv/state/attitude messages')
    os.makedirs(out_dir, exist_ok=True)
    label = label or os.path.basename(os.path.normpath(bag))
    files = plots.plot_run(series, out_dir, label=label, torque_limit=torque_limit)
    csv_path = os.path.join(out_dir, 'timeseries.csv')
    series.to_csv(csv_path)
    status = 'ok' if reader.status == 'complete' else 'error'
    message = None if status == 'ok' else 'bag truncated: ' + reader.recovery['error']
    scenario = {'name': label, 'source': 'bag', 'bag': reader.path,
                'dt': step_of(series['t'])}
    if torque_limit is not None:
        scenario['torque_limit_Nm'] = torque_limit
    summary_path = os.path.join(out_dir, 'summary.json')
    summary.write_summary(
        summary.summarize(series, scenario, recorder_wall_time(reader), status, message),
        summary_path)
    return files + [csv_path, summary_path]


def step_of(t):
    """The step [s] of a stamp column: the median spacing, rounded to whole nanoseconds."""
    if len(t) < 2:
        return 0.01
    return round(float(np.median(np.diff(t))) * 1e9) / 1e9


def recorder_wall_time(reader):
    """Wall time of the recording from recorder_stats.json [s] (0.0 when unknown)."""
    path = os.path.join(reader.bag_dir or '', 'recorder_stats.json')
    if reader.bag_dir and os.path.isfile(path):
        with open(path, encoding='utf-8') as handle:
            return float(json.load(handle).get('wall_duration_s') or 0.0)
    return 0.0


def main(argv=None):
    parser = argparse.ArgumentParser(prog='scripts/plot_bag.sh')
    parser.add_argument('bag')
    parser.add_argument('--out', help='output directory (default: BAG/plots)')
    parser.add_argument('--prefix', default='', help='topic namespace, e.g. /seso')
    parser.add_argument('--torque-limit', type=float, help='actuator limit per axis [N m]')
    args = parser.parse_args(argv)
    out = args.out or os.path.join(args.bag, 'plots')
    try:
        files = plot_bag(args.bag, out, prefix=args.prefix, torque_limit=args.torque_limit)
    except bag_reader.BagError as exc:
        print(f'plot_bag: error: {exc}', file=sys.stderr)
        return 2
    for path in files:
        print(path)
    return 0


if __name__ == '__main__':
    sys.exit(main())
