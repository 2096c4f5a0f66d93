"""Schafer & Turek 2D-2 (Re = 100) with the interpolated cylinder wall: the drag and lift over the last ``sampled``
seconds after ``spin_up`` seconds from the inlet parabola, sampled every step, and what of Cd max is sound.

    python benchmarks/shedding_spectrum.py CELLS U_MAX_LATTICE [--fluid lbm_trt] [--spin-up 15] [--sampled 3]

prints the mean Cd, Cd max and Cl max over the sampled window, St from the lift's zero crossings, the largest
components of the drag's spectrum, and Cd max with the drag's components above 2.5 times the shedding frequency
removed (the channel's acoustic modes; docs/validation/lbm_bgk.md, 2D-2)."""

import argparse
import time

import numpy as np
from hybrid2d_core.scheduler import Simulation
from hybrid2d_lbm_bgk.cases import parabolic_start, schafer_turek

DIAMETER, MEAN_SPEED = 0.1, 1.0  # D [m] and U_mean [m/s] of 2D-2
DYNAMIC = 0.5 * 1.0 * MEAN_SPEED**2 * DIAMETER  # rho U_mean^2 D / 2 [N/m]


def coefficients(cells: int, u_max_lattice: float, fluid: str, spin_up: float, sampled: float):
    """(Cd, Cl) every step over the last ``sampled`` s, and the fluid's dt [s]."""
    sim = Simulation(schafer_turek(100, cells, u_max_lattice=u_max_lattice,
                                   wall="interpolated_quadratic").with_fluid_solver(fluid))
    parabolic_start(sim.fluid, 1.5)
    sim.advance(int(round(spin_up / sim.fluid.dt)))
    series = []
    for _ in range(int(round(sampled / sim.fluid.dt))):
        sim.advance(1)
        series.append(sim.fluid.obstacle_forces()["cylinder"])
    return np.array(series) / DYNAMIC, sim.fluid.dt


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cells", type=int, help="cells per diameter")
    parser.add_argument("u_max", type=float, help="U_m on the lattice")
    parser.add_argument("--fluid", default="lbm_trt")
    parser.add_argument("--spin-up", type=float, default=15.0, help="seconds before sampling")
    parser.add_argument("--sampled", type=float, default=3.0, help="seconds sampled")
    args = parser.parse_args()
    started = time.perf_counter()
    series, dt = coefficients(args.cells, args.u_max, args.fluid, args.spin_up, args.sampled)
    drag, lift = series.T
    centred = lift - lift.mean()
    up = np.flatnonzero((centred[:-1] < 0) & (centred[1:] >= 0))
    crossings = (up + centred[up] / (centred[up] - centred[up + 1])) * dt
    shedding = 1.0 / np.diff(crossings).mean()  # [Hz]
    strouhal = shedding * DIAMETER / MEAN_SPEED
    frequency = np.fft.rfftfreq(drag.size, dt)
    spectrum = np.fft.rfft(drag - drag.mean())
    amplitude = 2 * np.abs(spectrum) / drag.size
    largest = sorted(np.argsort(amplitude)[::-1][:8])
    spectrum[frequency > 2.5 * shedding] = 0
    without_sound = np.fft.irfft(spectrum, drag.size) + drag.mean()
    print(f"2D-2, {args.fluid}, D = {args.cells}, U_m = {args.u_max} (lattice), {args.spin_up:g} s spin-up: "
          f"mean Cd {drag.mean():.4f}, Cd max {drag.max():.4f}, Cl max {lift.max():.4f}, St {strouhal:.4f} "
          f"({len(up)} periods)")
    print("drag components (Hz: amplitude): " + ", ".join(f"{frequency[i]:.2f}: {amplitude[i]:.4f}" for i in largest))
    print(f"Cd max without the components above 2.5 f_shedding: {without_sound.max():.4f} "
          f"({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
