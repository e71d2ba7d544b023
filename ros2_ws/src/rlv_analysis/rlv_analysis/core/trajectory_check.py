"""Trajectory check of the guidance profile with perfect attitude tracking (docs/guidance.md).

The 6-DOF truth model flies the filtered guidance command exactly: before every step the
plant's attitude is set to the commanded (alpha_d, beta_d, gamma_d) for the current velocity
(``frames.attitude_from_aero_roll``) with zero body rates, so only the translational motion
(gravity, US76, HORUS-2B lift and drag) matters. It is how the bank profile was tuned so that
the flight lasts about 500 s from Mach 20 to Mach 3.

Run: ``python -m rlv_analysis.core.trajectory_check [--dt 0.05] [--bank-scale 1.0]``.
"""
import argparse
import dataclasses
import math

import numpy as np
from rlv_common.core import frames
from rlv_dynamics.core.plant import PlantConfig, RLVPlant
from rlv_guidance.core.guidance import Guidance, GuidanceConfig


@dataclasses.dataclass(frozen=True)
class TrajectorySummary:
    """Figures of a perfect-tracking flight (SI units; angles in degrees)."""

    end_time: float
    end_mach: float
    end_altitude: float
    range_flown: float
    peak_dynamic_pressure: float
    max_abs_psi_deg: float
    max_altitude: float
    end_heading_deg: float
    end_crossrange: float
    reached_mach_end: bool


def run(plant_params=None, guidance_params=None, dt=0.05, mach_end=3.0, t_max=700.0,
        history=None):
    """Fly the guidance with perfect tracking until Mach ``mach_end`` (or ``t_max``).

    ``history``, if a list, receives ``(t, mach, altitude, q, theta, heading, bank, psi)``.
    """
    params = {'disturbance.enabled': False, **(plant_params or {})}
    plant = RLVPlant(PlantConfig.from_params(params))
    guidance = Guidance(GuidanceConfig.from_params({'dt': dt, **(guidance_params or {})}))
    out = plant.outputs()
    guidance.reset(out.mach, out.position_L, out.orientation_q_LB, out.velocity_B)
    start = out.position_L.copy()
    re = plant.config.earth_radius
    peak_q = max_psi = max_h = 0.0
    while True:
        command, _ = guidance.command
        c_bl, _, _ = frames.attitude_from_aero_roll(*command, out.velocity_L)
        plant.set_attitude(frames.quaternion_from_dcm(frames.transpose(c_bl)))
        out = plant.outputs()
        peak_q = max(peak_q, out.dynamic_pressure)
        max_psi = max(max_psi, abs(out.euler_angles[1]))
        max_h = max(max_h, out.altitude)
        if history is not None:
            history.append((out.time, out.mach, out.altitude, out.dynamic_pressure,
                            out.flight_path_angle, out.heading, out.bank_angle,
                            out.euler_angles[1]))
        if out.mach <= mach_end or out.time >= t_max:
            break
        guidance.update(out.mach, out.position_L, out.orientation_q_LB, out.velocity_B, dt)
        plant.step((0.0, 0.0, 0.0), dt)
        out = plant.outputs()
    a = np.array([start[0], start[1] + re, start[2]])
    b = np.array([out.position_L[0], out.position_L[1] + re, out.position_L[2]])
    central = math.atan2(np.linalg.norm(np.cross(a, b)), float(a @ b))
    return TrajectorySummary(
        end_time=out.time, end_mach=out.mach, end_altitude=out.altitude,
        range_flown=central * re, peak_dynamic_pressure=peak_q,
        max_abs_psi_deg=math.degrees(max_psi), max_altitude=max_h,
        end_heading_deg=math.degrees(out.heading),
        end_crossrange=float(out.position_L[2]), reached_mach_end=out.mach <= mach_end)


def design_bank_reversals(magnitude_deg=58.0, manoeuvre_deg=70.0, corridor_deg=4.0,
                          ramp=12.0, dt=0.05, plant_params=None, max_reversals=12):
    """Place bank reversals so the heading stays within ``corridor_deg`` of 180 deg.

    Starts from the fixed head of the profile (roll-in to ``+magnitude`` over 10 s, the
    large manoeuvre to ``-manoeuvre`` at 77-90 s and back at 140-150 s) and, one at a time,
    adds a ``ramp``-second reversal when the heading leaves the corridor on the side the
    current bank drives it to (positive bank lowers the heading). This is how the default
    table of ``profile.py`` was made; the result is frozen there so that guidance stays a
    plain time table.

    Returns
    -------
    tuple
        ``(times, banks_deg, summary)``.
    """
    times = [0.0, 10.0, 77.0, 90.0, 140.0, 150.0]
    banks = [0.0, magnitude_deg, magnitude_deg, -manoeuvre_deg, -manoeuvre_deg, magnitude_deg]
    summary = None
    for _ in range(max_reversals):
        history = []
        params = {'bank_schedule.time': times, 'bank_schedule.bank_deg': banks}
        try:
            summary = run(plant_params, params, dt=dt, history=history)
        except ValueError:  # the tail bank, held too long, turned the vehicle away
            summary = None
        reversal = None
        sign = 1.0 if banks[-1] > 0 else -1.0
        for t, _, _, _, _, heading, _, _ in history:
            error = (math.degrees(heading) % 360.0) - 180.0
            if t > times[-1] + 5.0 and sign * error < -corridor_deg:
                reversal = round(t, 1)
                break
        if reversal is None:
            break
        times += [reversal, reversal + ramp]
        banks += [banks[-1], -banks[-1]]
    return times, banks, summary


def main(argv=None):
    """Command line: print the perfect-tracking figures of the default profile."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--dt', type=float, default=0.05)
    parser.add_argument('--bank-scale', type=float, default=1.0,
                        help='multiply the default bank profile (sensitivity check)')
    parser.add_argument('--design', action='store_true',
                        help='re-run the reversal placement (design_bank_reversals)')
    args = parser.parse_args(argv)
    if args.design:
        times, banks, summary = design_bank_reversals(dt=args.dt)
        print('bank_schedule.time:', times)
        print('bank_schedule.bank_deg:', banks)
        print(summary)
        return
    config = GuidanceConfig()
    guidance_params = {'bank_schedule.bank_deg': [b * args.bank_scale for b in config.bank_deg]}
    summary = run(guidance_params=guidance_params, dt=args.dt)
    for field in dataclasses.fields(summary):
        print(f'{field.name:24s} {getattr(summary, field.name)}')


if __name__ == '__main__':
    main()
