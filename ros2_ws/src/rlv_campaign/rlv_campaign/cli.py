"""CLI of Monte Carlo campaigns (``scripts/run_campaign.sh``).

Usage::

    scripts/run_campaign.sh CAMPAIGN.yaml [--runs N] [--seed S] [--duration S]
        [--workers W | --scheduler tcp://HOST:PORT] [--out DIR] [--resume DIR] [--quiet]

Exit status: 0 every (run, scenario) has a row (diverged and failed flights are rows);
1 the campaign could not run (scheduler unreachable, cluster failure); 2 bad input (unknown
dispersion key, bad distribution, bad option), nothing was flown; 130/143 interrupted by
Ctrl-C/SIGTERM, the finished flights are kept and ``--resume DIR`` continues.
"""
import argparse
import dataclasses
import json
import os
import signal
import sys
import time

from rlv_campaign import results, runner
from rlv_campaign import spec as spec_mod

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2


def build_parser():
    """Argument parser of the campaign CLI."""
    parser = argparse.ArgumentParser(
        prog='run_campaign.sh',
        description='Monte Carlo campaign of the in-process reference closed loop on Dask: '
                    'dispersed parameters, paired scenarios, results table and report.')
    parser.add_argument('campaign', nargs='?', default=None,
                        help='campaign YAML (optional with --resume)')
    parser.add_argument('--runs', type=int, default=None, help='runs per scenario')
    parser.add_argument('--seed', type=int, default=None, help='campaign seed')
    parser.add_argument('--duration', type=float, default=None, help='simulated time [s]')
    cluster = parser.add_mutually_exclusive_group()
    cluster.add_argument('--workers', type=int, default=None,
                         help='local worker processes (default: the number of cores)')
    cluster.add_argument('--scheduler', default=None,
                         help='address of an existing Dask scheduler, tcp://HOST:PORT')
    parser.add_argument('--out', default=None, help='campaign directory (default runs/...)')
    parser.add_argument('--resume', default=None, metavar='DIR',
                        help='continue the campaign in DIR without re-flying finished runs')
    parser.add_argument('--no-report', action='store_true', help='skip report.md and figures')
    parser.add_argument('--quiet', action='store_true', help='no progress on stderr')
    return parser


def _error(message):
    print(f'run_campaign: error: {message}', file=sys.stderr)


def _default_out():
    root = os.environ.get('RLV_ROOT', os.getcwd())
    stamp = time.strftime('%Y%m%d-%H%M%S')
    return os.path.join(root, 'runs', f'campaign-{stamp}-{os.getpid()}')


def _resume_spec(args):
    stored = os.path.join(args.resume, results.CAMPAIGN_YAML)
    if not os.path.isfile(stored):
        raise spec_mod.SpecError(f'--resume {args.resume}: no {results.CAMPAIGN_YAML} there')
    spec = spec_mod.load(stored)
    for name in ('seed', 'duration'):
        value = getattr(args, name)
        if value is not None and value != getattr(spec, name):
            raise spec_mod.SpecError(f'--resume {args.resume}: --{name} {value} differs from '
                                     f"the campaign's {getattr(spec, name)}")
    if args.campaign is not None:
        given = spec_mod.load(args.campaign).with_overrides(seed=args.seed,
                                                            duration=args.duration)
        mine, theirs = spec.to_document(), given.to_document()
        mine.pop('runs'), theirs.pop('runs')
        if mine != theirs:
            raise spec_mod.SpecError(f'{args.campaign} differs from the campaign in '
                                     f'{args.resume} (only --runs may change on resume)')
    spec = dataclasses.replace(spec, path=_original_path(args.resume, spec.path))
    return spec.with_overrides(runs=args.runs), args.resume


def _original_path(out_dir, fallback):
    """The campaign file the directory was started from (campaign.json), else ``fallback``."""
    try:
        with open(os.path.join(out_dir, results.CAMPAIGN_JSON), encoding='utf-8') as stream:
            return json.load(stream)['spec']['path']
    except (OSError, ValueError, KeyError):
        return fallback


def resolve(args):
    """``(spec, out_dir)`` from the arguments; `SpecError` on bad input."""
    if args.workers is not None and args.workers < 1:
        raise spec_mod.SpecError(f'--workers must be >= 1, got {args.workers}')
    if args.scheduler is not None and not args.scheduler.startswith(('tcp://', 'tls://')):
        raise spec_mod.SpecError(f'--scheduler must be tcp://HOST:PORT, got {args.scheduler!r}')
    if args.resume is not None:
        if args.out is not None and os.path.abspath(args.out) != os.path.abspath(args.resume):
            raise spec_mod.SpecError('--out and --resume name different directories')
        return _resume_spec(args)
    if args.campaign is None:
        raise spec_mod.SpecError('a campaign file is required (or --resume DIR)')
    spec = spec_mod.load(args.campaign).with_overrides(args.runs, args.seed, args.duration)
    out_dir = args.out or _default_out()
    if os.path.isdir(out_dir) and results.completed_keys(out_dir):
        raise spec_mod.SpecError(f'{out_dir} already holds flights; use --resume {out_dir}')
    return spec, out_dir


def _raise_interrupt(signum, _frame):
    raise runner.CampaignInterrupted(128 + signum)


def main(argv=None):
    """Entry point; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        spec, out_dir = resolve(args)
    except (spec_mod.SpecError, ValueError, OSError) as err:
        _error(str(err))
        return EXIT_BAD_INPUT
    signal.signal(signal.SIGINT, _raise_interrupt)
    signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        info = runner.run_campaign(spec, out_dir, args.workers, args.scheduler, args.quiet)
    except runner.CampaignInterrupted as err:
        print(f'run_campaign: interrupted; finished flights kept in {out_dir} '
              f'(continue with --resume {out_dir})', file=sys.stderr)
        return err.exit_status
    except (spec_mod.SpecError, ValueError) as err:
        _error(f'bad parameters: {err}')
        return EXIT_BAD_INPUT
    except (OSError, TimeoutError) as err:
        _error(f'campaign failed: {type(err).__name__}: {err}')
        return EXIT_FAILED
    if not args.no_report:
        # Lazy: the report imports matplotlib.pyplot (0.6 s), which --no-report and the
        # input checks need not wait for.
        from rlv_campaign import report  # noqa: PLC0415
        report.write_report(out_dir)
    counts = ', '.join(f'{k} {v}' for k, v in sorted(info['status_counts'].items()))
    print(f'campaign: {info["flights_total"]} rows ({counts}) in {info["wall_time_s"]:.1f} s '
          f'-> {os.path.join(out_dir, results.RESULTS_FILE)}', file=sys.stderr)
    return EXIT_OK


if __name__ == '__main__':
    sys.exit(main())
