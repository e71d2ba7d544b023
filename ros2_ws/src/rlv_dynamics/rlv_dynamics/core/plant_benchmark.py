"""Per-call cost of the truth model's step, outputs and truth terms.

``python -m rlv_dynamics.core.plant_benchmark`` prints it.
"""
import math
import time

from rlv_dynamics.core.plant import RLVPlant


def benchmark(steps=5000, repeats=5):
    """Per-call cost [us] of step(), outputs() and truth_lumped_terms() (best of repeats).

    The plant flies the default initial condition with a small constant torque; the best
    repeat is reported because the machine is shared (wall-clock noise only adds time).
    """
    plant = RLVPlant()
    torque = (1.0e3, -2.0e3, 3.0e3)
    best = {'step': math.inf, 'outputs': math.inf, 'truth_lumped_terms': math.inf}
    for _ in range(repeats):
        plant.reset()
        t0 = time.perf_counter()
        for _ in range(steps):
            plant.step(torque, 0.01)
        t1 = time.perf_counter()
        for _ in range(steps):
            plant._outputs = None
            plant.outputs()
        t2 = time.perf_counter()
        for _ in range(steps):
            plant.truth_lumped_terms(torque)
        t3 = time.perf_counter()
        for key, span in (('step', t1 - t0), ('outputs', t2 - t1),
                          ('truth_lumped_terms', t3 - t2)):
            best[key] = min(best[key], span / steps * 1e6)
    return best


if __name__ == '__main__':
    for name, cost in benchmark().items():
        print(f'{name:20s} {cost:7.2f} us per call')
