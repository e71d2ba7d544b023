"""US Standard Atmosphere 1976: density and speed of sound from a packaged table.

Executive summary
-----------------
The table ``data/us76_atmosphere.csv`` (geometric altitude 0-81 km every 100 m, natural log
of the density and the speed of sound) was built ONCE from the ``ambiance`` package
(``python -m rlv_dynamics.core.atmosphere --build``); the runtime reads only the CSV.
Between nodes, ``ln(rho)`` and ``a`` are interpolated linearly: against ambiance the largest
relative error is 4.0e-4 (density) and 2.0e-4 (speed of sound), at the layer boundaries where
the temperature gradient jumps between nodes; elsewhere it is ~1e-6 (docs/plant.md sec. 4).

Assumptions and limitations: geometric altitude above the spherical Earth of the plant.
Above the table's top (81 km, the limit of ambiance) the density is extrapolated with the
scale height of the top 1 km (isothermal layer) and the speed of sound is held, up to
``extrapolation_ceiling`` (default 100 km); beyond that, and below 0 m, ``AtmosphereRangeError``.
"""
import argparse
import csv
from importlib import resources
import math
import os

import numpy as np
from rlv_common.core.jit import compiled

TABLE_FILE = 'us76_atmosphere.csv'
TABLE_STEP = 100.0  # m
TABLE_TOP = 81000.0  # m, the limit of ambiance
DEFAULT_CEILING = 100000.0  # m


class AtmosphereRangeError(ValueError):
    """Altitude outside the range the atmosphere model covers."""


def default_table_path():
    """Path of the packaged US76 table."""
    return str(resources.files('rlv_dynamics').joinpath('data', TABLE_FILE))


class US76Atmosphere:
    """Density and speed of sound of US76 from a uniform log-density table.

    Parameters
    ----------
    table_path : str, optional
        CSV with columns ``altitude_m, ln_density, speed_of_sound`` on a uniform grid
        starting at 0 m (default: the packaged table).
    extrapolation_ceiling : float
        Highest altitude [m] served by extrapolation above the table (<= top disables it).
    density_scale : float
        Factor on the density (a dispersed atmosphere); 1 leaves the table untouched.
    """

    def __init__(self, table_path=None, extrapolation_ceiling=DEFAULT_CEILING,
                 density_scale=1.0):
        path = table_path or default_table_path()
        if not os.path.isfile(path):
            raise FileNotFoundError(f'atmosphere table not found: {path}')
        altitudes, ln_rho, sound = [], [], []
        with open(path, encoding='utf-8') as stream:
            for row in csv.DictReader(line for line in stream if not line.startswith('#')):
                altitudes.append(float(row['altitude_m']))
                ln_rho.append(float(row['ln_density']))
                sound.append(float(row['speed_of_sound']))
        if len(altitudes) < 11 or altitudes[0] != 0.0:
            raise ValueError(f'atmosphere table {path} must start at 0 m with >= 11 rows')
        self._step = altitudes[1] - altitudes[0]
        for k, h in enumerate(altitudes):
            if abs(h - k * self._step) > 1e-6:
                raise ValueError(f'atmosphere table {path} is not uniform at row {k} ({h} m)')
        if density_scale != 1.0:
            ln_rho = [value + math.log(density_scale) for value in ln_rho]
        self._ln_rho = np.array(ln_rho)
        self._sound = np.array(sound)
        self._last = len(altitudes) - 1
        self.top = altitudes[-1]
        self.ceiling = max(float(extrapolation_ceiling), self.top)
        # Scale height of the top 1 km, used above the table (isothermal extrapolation).
        span = min(10, self._last)
        self._top_slope = (ln_rho[-1] - ln_rho[-1 - span]) / (span * self._step)
        # The scalars of table_lookup after the two columns (the plant's compiled path).
        self.lookup_scalars = np.array((self._step, self.top, self.ceiling, self._top_slope))

    def density_sound_speed(self, altitude):
        """Density [kg/m^3] and speed of sound [m/s] at geometric ``altitude`` [m]."""
        rho, sound, inside = table_lookup(float(altitude), self._ln_rho, self._sound,
                                          self.lookup_scalars)
        if not inside:
            raise self.range_error(altitude)
        return rho, sound

    def range_error(self, altitude):
        """The `AtmosphereRangeError` naming ``altitude`` [m] and the model's range."""
        return AtmosphereRangeError(
            f'altitude {altitude!r} m is outside the US76 model range [0, {self.ceiling}] m')

    def density(self, altitude):
        """Density [kg/m^3] at ``altitude`` [m]."""
        return self.density_sound_speed(altitude)[0]

    def speed_of_sound(self, altitude):
        """Speed of sound [m/s] at ``altitude`` [m]."""
        return self.density_sound_speed(altitude)[1]


@compiled
def table_lookup(altitude, ln_rho, sound, scalars):
    """``(rho, a, inside)`` at ``altitude`` [m] from the uniform table (the one implementation).

    ``ln_rho`` and ``sound`` are the table's columns on the grid ``k * step`` from 0 m;
    ``scalars = (step, top, ceiling, top_slope)``. Between nodes ln(rho) and a are linear;
    above the top, up to the ceiling, ln(rho) continues with ``top_slope`` and a is held.
    Outside [0, ceiling] (or NaN) ``inside`` is False and rho, a are NaN.
    """
    step, top, ceiling, top_slope = scalars[0], scalars[1], scalars[2], scalars[3]
    last = ln_rho.shape[0] - 1
    x = altitude / step
    if altitude >= 0.0 and x < last:
        k = int(x)
        f = x - k
        lr0 = ln_rho[k]
        a0 = sound[k]
        return math.exp(lr0 + f * (ln_rho[k + 1] - lr0)), a0 + f * (sound[k + 1] - a0), True
    if altitude == top:
        return math.exp(ln_rho[last]), sound[last], True
    if top < altitude <= ceiling:
        return math.exp(ln_rho[last] + top_slope * (altitude - top)), sound[last], True
    return math.nan, math.nan, False


def build_table(path, step=TABLE_STEP, top=TABLE_TOP):
    """Write the US76 table from ``ambiance`` (build time only; runtime never imports it)."""
    from ambiance import Atmosphere  # noqa: PLC0415 (optional build-time dependency)
    count = int(round(top / step)) + 1
    altitudes = [k * step for k in range(count)]
    atmosphere = Atmosphere(altitudes)
    with open(path, 'w', encoding='utf-8', newline='') as stream:
        stream.write('# US Standard Atmosphere 1976 from ambiance (geometric altitude); '
                     'built by python -m rlv_dynamics.core.atmosphere --build\n')
        writer = csv.writer(stream, lineterminator='\n')
        writer.writerow(['altitude_m', 'ln_density', 'speed_of_sound'])
        for h, rho, sound in zip(altitudes, atmosphere.density, atmosphere.speed_of_sound):
            writer.writerow([f'{h:.1f}', repr(math.log(float(rho))), repr(float(sound))])
    return path


def main(argv=None):
    """Command line: ``--build PATH`` regenerates the table (needs ambiance)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--build', metavar='PATH', help='write the table to PATH')
    args = parser.parse_args(argv)
    if args.build:
        print(build_table(args.build))
    else:
        atmosphere = US76Atmosphere()
        for h in (0.0, 30e3, 50e3, 70e3, 81e3):
            rho, sound = atmosphere.density_sound_speed(h)
            print(f'h = {h / 1e3:5.1f} km  rho = {rho:.5e} kg/m^3  a = {sound:.3f} m/s')


if __name__ == '__main__':
    main()
