"""Gain conditions of Mu et al. (2019): Table 1 (SESO), eq. (32) (super-twisting), (21)/(39).

Executive summary
-----------------
:func:`check_param_blocks` evaluates every stability condition the paper states for the gains
of a parameter file and returns one :class:`Condition` row per condition (value, bound,
PASS/FAIL). Decisions (docs/controllers.md, docs/errata.md):

* Table 1's "I" is the scalar 1: the observers are applied per axis with scalar gains, so
  ``4I + beta^2`` is ``4 + beta^2`` and ``sqrt(8 sqrt 2 + 12 I)`` is 4.8284.
* The E11a bound (Table 1, from eq. 13) contains ``sigm^2(E11)``, which depends on the state;
  it is evaluated at sigm = 0, the worst case (the largest bound), so PASS is sufficient.
* Besides the printed range of beta_s1, the condition it was derived from, Q_SESO > 0 of
  eq. (11), is listed: it also requires beta_s1 > sqrt(12 - 8 sqrt 2) = 0.8284.
* Eq. (10) defines epsilon = (E11a^2 - beta_s1^2 - 4)/(2 E11a) and the proof needs
  E11b = beta_s2 / epsilon with epsilon > 0; both the epsilon implied by the file's b
  (Table 1) and the consistency with eq. (10) are listed.
* Eq. (32) is listed together with the matrix conditions it is meant to ensure, P > 0 and
  Q > 0 of (31) and Xi > 0 of (34), evaluated numerically.
* Quantities the paper leaves free come from a ``gain_check`` block of the file
  (``varpi_1``, ``varpi_2``, ``delta_1``, ``delta_2``, ``observer``) or from
  :data:`DEFAULTS`.
"""
from dataclasses import asdict, dataclass
import math

import numpy as np
from rlv_common.core.params import (
    check_known_keys,
    GRAPH_KEYS,
    ParamFileError,
    QOS_OVERRIDES_PREFIX,
    read_param_blocks,
    require_number,
)
from rlv_observer.core import parameters as observer_parameters
from rlv_observer.core.seso import SESOGains
from rlv_observer.core.steso import STESOGains

from .parameters import INNER_CONTROLLER_DEFAULTS, OUTER_CONTROLLER_DEFAULTS
from .super_twisting import InnerControllerGains, OuterControllerGains

# Documented defaults of the free quantities (docs/controllers.md, "Gain checker").
DEFAULTS = {
    'varpi_1': 1.0,   # bound of ||d(Delta f)/dt|| [rad/s^2] (Sec. V SISO: |d cos t/dt| <= 1)
    'varpi_2': 1.0,   # bound of the inner lumped-disturbance derivative [rad/s^3]
    'delta_1': 0.1,   # Theorem 2: ||v|| <= delta_1 ||s_Omega|| [1/s]
    'delta_2': 0.1,   # same bound for the inner loop [1/s]
    'observer': 'both',
}
OBSERVER_CHOICES = ('seso', 'steso', 'both')
REQUIRED_BLOCKS = ('outer_controller', 'inner_controller', 'outer_observer', 'inner_observer')
# The keys each checked block may hold, with the defaults its node declares.
DECLARATIONS = {
    'outer_controller': OUTER_CONTROLLER_DEFAULTS,
    'inner_controller': INNER_CONTROLLER_DEFAULTS,
    'outer_observer': observer_parameters.OUTER_OBSERVER_DEFAULTS,
    'inner_observer': observer_parameters.INNER_OBSERVER_DEFAULTS,
}
# Relative tolerance of the equality E11b = beta_s2 / epsilon (eq. 10).
EQUALITY_RTOL = 1e-6


class GainCheckError(ValueError):
    """Bad input to the gain checker (missing block, bad value, unknown observer)."""


@dataclass(frozen=True)
class Condition:
    """One checked condition; ``passed`` is None when it does not apply (N/A)."""

    block: str
    condition: str
    equation: str
    value: float
    bound: str
    passed: object
    note: str = ''

    @property
    def status(self):
        """'PASS', 'FAIL' or 'N/A'."""
        return 'N/A' if self.passed is None else ('PASS' if self.passed else 'FAIL')

    def as_dict(self):
        """JSON-friendly dict including the status."""
        row = asdict(self)
        row['status'] = self.status
        row['value'] = None if not math.isfinite(self.value) else self.value
        return row


def _lambda_min(matrix):
    return float(np.linalg.eigvalsh(np.asarray(matrix, dtype=float)).min())


def q_seso(beta_1):
    """Q_SESO of eq. (11) with I = 1."""
    off = 4.0 - 3.0 * beta_1 ** 2
    return 0.5 * np.array([[2.0 * beta_1 ** 3, off], [off, 4.0 * beta_1]])


def e11a_bound(gains, varpi):
    """Right-hand side of Table 1's E11a condition at sigm(E11) = 0 (its maximum)."""
    lam = _lambda_min(q_seso(gains.beta_1))
    if lam <= 0.0:
        return math.inf
    return 2.0 * 4.0 * varpi * math.sqrt(4.0 + gains.beta_1 ** 2) / (gains.beta_2 * lam)


def seso_conditions(block, gains, varpi, varpi_name):
    """Rows of Table 1 (and eqs. 10, 11) for one SESO."""
    beta_1, beta_2, a, b = gains.beta_1, gains.beta_2, gains.a, gains.b
    upper = math.sqrt(8.0 * math.sqrt(2.0) + 12.0)
    lam = _lambda_min(q_seso(beta_1))
    eps_table = beta_2 / b
    eps_10 = (a * a - beta_1 * beta_1 - 4.0) / (2.0 * a)
    bound_a = e11a_bound(gains, varpi)
    rows = [
        Condition(block, '0 < beta_1 < sqrt(8 sqrt2 + 12)', 'Table 1', beta_1,
                  f'(0, {upper:.4f})', 0.0 < beta_1 < upper),
        Condition(block, 'lambda_min(Q_SESO) > 0', 'eq. (11)', lam, '> 0', lam > 0.0,
                  'needs 0.8284 < beta_1 < 4.8284'),
        Condition(block, 'beta_2 > 0', 'Table 1', beta_2, '> 0', beta_2 > 0.0),
        Condition(block, 'epsilon = beta_2 / b > 0', 'Table 1', eps_table, '> 0',
                  eps_table > 0.0),
        Condition(block, 'epsilon = (a^2 - beta_1^2 - 4)/(2a) > 0', 'eq. (10)', eps_10, '> 0',
                  eps_10 > 0.0),
    ]
    if eps_10 > 0.0:
        target = beta_2 / eps_10
        rows.append(Condition(block, 'b = beta_2 / epsilon(10)', 'eq. (10), Table 1', b,
                              f'= {target:.6g}',
                              math.isclose(b, target, rel_tol=EQUALITY_RTOL)))
    else:
        rows.append(Condition(block, 'b = beta_2 / epsilon(10)', 'eq. (10), Table 1', b,
                              'undefined', False, 'epsilon of eq. (10) is not > 0'))
    rows.append(Condition(
        block, f'a > 2 (4 {varpi_name} sqrt(4+beta_1^2) / (beta_2 lambda_min(Q)))',
        'Table 1, eq. (13)', a, f'> {bound_a:.6g}', a > bound_a,
        f'{varpi_name} = {varpi:g}; sigm^2(E11) = 0 (worst case)'))
    return rows


def steso_conditions(block, gains):
    """STESO (eq. 42): the paper states no range; positivity and 0 < a < 1."""
    rows = [Condition(block, f'steso.{name} > 0', 'eq. (42)', getattr(gains, name), '> 0',
                      getattr(gains, name) > 0.0) for name in ('beta_1', 'beta_2', 'beta_3',
                                                                'beta_4')]
    rows.append(Condition(block, '0 < steso.a < 1', 'eq. (42)', gains.a, '(0, 1)',
                          0.0 < gains.a < 1.0, 'exponents (a+1)/2 and a below 1'))
    return rows


def st_matrices(k1, k2, k3, k4, delta):
    """P, Q of eq. (31) and Xi of eq. (34) for gains k1..k4 and the bound delta."""
    p_matrix = np.array([
        [0.5 * k1 ** 3 + k1 * k3, 0.0, -0.5 * k1 ** 2],
        [0.0, k1 * k4 + 2.5 * k2 ** 2 * k1 - 1.5 * k1 * k2 * delta, -1.5 * k1 * k2],
        [-0.5 * k1 ** 2, -1.5 * k1 * k2, 0.5 * k1]])
    q13 = -0.75 * k1 * delta
    q23 = -k2 ** 2 - 0.5 * k2 * delta
    q_matrix = np.array([
        [k2 * k3 + 2.0 * k1 ** 2 * k2 - (0.5 * k1 ** 2 + 2.0 * k3) * delta, 0.0, q13],
        [0.0, k2 * k4 + k2 ** 3 - (k2 ** 2 + 2.0 * k4) * delta, q23],
        [q13, q23, k2]])
    xi_matrix = 0.5 * np.array([
        [4.0 * k3 + k1 ** 2, k1 * k2, -k1],
        [k1 * k2, 2.0 * k4 + k2 ** 2, -k2],
        [-k1, -k2, 2.0]])
    return p_matrix, q_matrix, xi_matrix


def controller_conditions(block, gains, delta, delta_name):
    """Rows of (21)/(39) and eq. (32), plus P, Q > 0 (31) and Xi > 0 (34)."""
    if gains.law == 'linear':
        # The linear law has no surface and no super-twisting term: only its gain applies.
        return [Condition(block, 'k > 0', 'linear law (cf. 24)/(41)', gains.k, '> 0',
                          gains.k > 0.0, "law 'linear': (21)/(39), (31), (32), (34) N/A")]
    k1, k2, k3, k4 = gains.k1, gains.k2, gains.k3, gains.k4
    surface_applies = gains.law == 'proposed'
    na_note = '' if surface_applies else "not used by law 'compared' (s = e)"
    rows = [
        Condition(block, 'k > 0', 'eqs. (21)/(39)', gains.k, '> 0',
                  gains.k > 0.0 if surface_applies else None, na_note),
        Condition(block, '0 < gamma < 1', 'eqs. (21)/(39)', gains.gamma, '(0, 1)',
                  0.0 < gains.gamma < 1.0 if surface_applies else None,
                  na_note or 'finite-time argument (38)'),
        Condition(block, 'epsilon > 0', 'Sec. IV-A sat', gains.epsilon, '> 0',
                  gains.epsilon > 0.0),
        Condition(block, 'k1 > 0', 'eq. (32)', k1, '> 0', k1 > 0.0),
        Condition(block, f'k2 > 2 {delta_name}', 'eq. (32)', k2, f'> {2 * delta:.6g}',
                  k2 > 2.0 * delta, f'{delta_name} = {delta:g}'),
    ]
    if k2 - 2.0 * delta != 0.0:
        bound_3 = (9.0 / 16.0 * (k1 * delta) ** 2
                   + (0.5 * k1 ** 2 * delta - 2.0 * k1 ** 2 * k2) / (k2 - 2.0 * delta))
        rows.append(Condition(block, 'k3 > 9/16 (k1 d)^2 + (k1^2 d/2 - 2 k1^2 k2)/(k2 - 2d)',
                              'eq. (32)', k3, f'> {bound_3:.6g}', k3 > bound_3))
    else:
        rows.append(Condition(block, 'k3 > ...', 'eq. (32)', k3, 'undefined', False,
                              'k2 = 2 delta'))
    denominator = k1 ** 2 * k3 - 2.0 * delta ** 2 - 3.0 * delta * k1 ** 2
    if denominator > 0.0:
        bound_4 = (1.5 * k1 ** 2 * k2 + 3.0 * delta * k2) ** 2 / denominator + 2.0 * k2 ** 2
        rows.append(Condition(
            block, 'k4 > (1.5 k1^2 k2 + 3 d k2)^2 / (k1^2 k3 - 2d^2 - 3 d k1^2) + 2 k2^2',
            'eq. (32)', k4, f'> {bound_4:.6g}', k4 > bound_4))
    else:
        rows.append(Condition(block, 'k4 > (...)/(k1^2 k3 - 2d^2 - 3 d k1^2) + 2 k2^2',
                              'eq. (32)', k4, 'undefined', False,
                              f'denominator k1^2 k3 - 2d^2 - 3 d k1^2 = {denominator:.4g} '
                              '<= 0'))
    p_matrix, q_matrix, xi_matrix = st_matrices(k1, k2, k3, k4, delta)
    for label, matrix, equation in (('P', p_matrix, 'eq. (31)'), ('Q', q_matrix, 'eq. (31)'),
                                    ('Xi', xi_matrix, 'eq. (34)')):
        lam = _lambda_min(matrix)
        rows.append(Condition(block, f'lambda_min({label}) > 0', equation, lam, '> 0',
                              lam > 0.0))
    return rows


def _settings(blocks):
    raw = blocks.get('gain_check', {})
    check_known_keys(raw, DEFAULTS, 'gain_check')
    settings = dict(DEFAULTS)
    for key in ('varpi_1', 'varpi_2', 'delta_1', 'delta_2'):
        if key in raw:
            settings[key] = require_number(raw, key, strictly_positive=True,
                                           where='gain_check')
    if 'observer' in raw:
        settings['observer'] = raw['observer']
    return settings


def check_observer_name(name):
    """Validate an observer selection (seso, steso or both)."""
    if name not in OBSERVER_CHOICES:
        raise GainCheckError(f'unknown observer {name!r}; expected one of {OBSERVER_CHOICES}')
    return name


def check_param_blocks(blocks, observer=None):
    """All condition rows for parsed parameter blocks (``read_param_blocks`` output).

    Parameters
    ----------
    blocks : dict
        ``{block_name: {flat_param: value}}``; needs the four controller/observer blocks.
    observer : str, optional
        'seso', 'steso' or 'both'; overrides ``gain_check.observer``.

    Raises
    ------
    GainCheckError, rlv_common.core.params.ParamFileError
        On a missing block, an invalid gain, a key the block's node does not declare
        (``UnknownParameterError``, naming the closest declared key) or an unknown observer.

    Keys a block omits take the defaults its node declares, as the node itself would.
    """
    missing = [name for name in REQUIRED_BLOCKS if name not in blocks]
    if missing:
        raise GainCheckError(f'parameter file lacks the block(s) {missing}')
    shared = blocks.get('/**', {})
    for name in REQUIRED_BLOCKS:
        check_known_keys(blocks[name], set(DECLARATIONS[name]) | set(GRAPH_KEYS), name,
                         allowed_prefixes=(QOS_OVERRIDES_PREFIX,))
    merged = {name: {**DECLARATIONS[name], **shared, **blocks[name]} for name in REQUIRED_BLOCKS}
    settings = _settings(blocks)
    selected = check_observer_name(observer if observer is not None else settings['observer'])
    rows = []
    for block, varpi_name in (('outer_observer', 'varpi_1'), ('inner_observer', 'varpi_2')):
        params = merged[block]
        if selected in ('seso', 'both'):
            gains = SESOGains.from_params(params, prefix='seso.')
            rows += seso_conditions(block, gains, settings[varpi_name], varpi_name)
        if selected in ('steso', 'both'):
            rows += steso_conditions(block, STESOGains.from_params(params, prefix='steso.'))
    outer = OuterControllerGains.from_params(merged['outer_controller'])
    inner = InnerControllerGains.from_params(merged['inner_controller'])
    rows += controller_conditions('outer_controller', outer, settings['delta_1'], 'delta_1')
    rows += controller_conditions('inner_controller', inner, settings['delta_2'], 'delta_2')
    return rows


def check_param_file(path, observer=None):
    """Rows for a ROS 2 params YAML file (see :func:`check_param_blocks`)."""
    return check_param_blocks(read_param_blocks(path), observer)


def all_passed(rows):
    """True when no applicable condition fails."""
    return all(row.passed is not False for row in rows)


def format_table(rows):
    """Fixed-width text table of the rows."""
    header = ('block', 'condition', 'equation', 'value', 'bound', 'result')
    cells = [header] + [(r.block, r.condition, r.equation, f'{r.value:.6g}', r.bound,
                         r.status + (f'  ({r.note})' if r.note else '')) for r in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(5)]
    lines = []
    for index, row in enumerate(cells):
        lines.append('  '.join(cell.ljust(width) for cell, width in zip(row[:5], widths))
                     + '  ' + row[5])
        if index == 0:
            lines.append('-' * (sum(widths) + 2 * 5 + 6))
    failed = sum(1 for r in rows if r.passed is False)
    lines.append(f'{len(rows)} conditions: {len(rows) - failed} pass or N/A, {failed} fail')
    return '\n'.join(lines)


__all__ = ['Condition', 'GainCheckError', 'ParamFileError', 'check_param_file',
           'check_param_blocks', 'all_passed', 'format_table', 'DEFAULTS']
