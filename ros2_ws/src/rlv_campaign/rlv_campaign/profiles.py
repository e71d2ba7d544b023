"""Parameter profiles of the plant: an overlay document applied on top of the base file.

Executive summary
-----------------
A profile is a ROS 2 parameter file (node blocks with ``ros__parameters``) holding only the
keys it changes; `apply_profile(document, profile)` returns the base document with the
overlay merged in: mappings merged key by key, every other value (numbers, strings, lists)
replaced. A campaign names a profile with its top-level ``profile:`` field, either a shipped
name (a file ``<name>.yaml`` under ``share/rlv_bringup/config/profiles``, e.g. ``realistic``;
``paper`` is the base file itself) or the path of an overlay file. The overlay files are the
ones ``scripts/run_sim.sh --profile`` reads; this module merges them into the nested YAML
document a campaign's case files are written from. The merged document is what every case
file holds, so a case re-flies without the profile.

`overlay_for` is the one place that turns a profile name into its overlay, so that the
campaign and the simulators read the same file.
"""
import copy
import os

from rlv_bringup.core import scenarios
from rlv_common.core import params as params_mod
import yaml

PROFILES_DIR = 'profiles'
# The paper's profile is the base file itself: no overlay.
PAPER = 'paper'


def profiles_dir():
    """Directory of the shipped profiles (``share/rlv_bringup/config/profiles``)."""
    return os.path.join(scenarios.config_dir(), PROFILES_DIR)


def available_profiles():
    """Names of the shipped profiles (sorted; empty when none is installed)."""
    directory = profiles_dir()
    shipped = (sorted(name[:-5] for name in os.listdir(directory) if name.endswith('.yaml'))
               if os.path.isdir(directory) else [])
    return [PAPER] + [name for name in shipped if name != PAPER]


def overlay_for(profile):
    """The overlay document of a profile name or an overlay file path."""
    path = profile if os.path.isfile(profile) else os.path.join(profiles_dir(),
                                                                f'{profile}.yaml')
    if not os.path.isfile(path):
        raise ValueError(f'no profile file {path}')
    params_mod.read_param_blocks(path)          # validates the structure, names the cause
    with open(path, encoding='utf-8') as stream:
        return yaml.safe_load(stream) or {}


def merge(base, overlay):
    """``base`` with ``overlay`` merged in (mappings key by key, other values replaced)."""
    merged = copy.deepcopy(base)
    for key, value in overlay.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = merge(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def apply_profile(document, profile):
    """The parameter document ``document`` with the overlay of ``profile`` applied
    (``paper``: an unchanged copy)."""
    if profile == PAPER:
        return copy.deepcopy(document)
    return merge(document, overlay_for(profile))
