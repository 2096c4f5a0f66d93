"""Upward seepage through a bed of free discs: it stays put below Terzaghi's critical hydraulic gradient
i_c = (1 - n)(rho_s / rho_f - 1) and lifts above it.

A bed of fine sand (discs of 0.1-0.2 mm, uniform by number, 2650 kg m-3, seed 1) is settled on a floor periodic in
x (hybrid2d_core.beds) and put on a DEM wall three median diameters above a velocity inlet; water enters at the
superficial velocity q and leaves through a pressure outlet at the top (hybrid2d_imb_noble.geotech.seepage_scene:
imb_noble on lbm_trt, tau = 0.6, hydrodynamic ratio 0.8, the grains' weight and Archimedes force explicit, the
fluid without gravity so that its pressure is the excess pore pressure). Each q runs from rest for a fixed time;
the pressure drop across the bed gives the hydraulic gradient i = dp / (rho_f g L), and the discs' mean rise says
whether the bed moved. A first run well below the onset measures Darcy's law; the onset velocity q_c is where
that law reaches i_c, and the other runs are fractions of it.

    .venv/bin/python examples/fluidisation.py [--quick] [--solid-operator odd_bounce_reset]

Full: 200 discs, q / q_c = 0.3, 0.6, 0.8, 0.9, 1.1, 1.2, 1.4, 0.3 s each; ``--quick``: 120 discs, 0.3, 0.8 and
1.2, 0.15 s. Prints a table and writes examples/output/fluidisation_q<fraction>.nc (discs and fields at the end)
and fluidisation.png.
"""

import argparse
import math
from pathlib import Path

import attrs
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from hybrid2d_core import Material, OutputSpec, Simulation  # noqa: E402
from hybrid2d_core.beds import UniformSizes, build_bed  # noqa: E402
from hybrid2d_imb_noble import geotech  # noqa: E402

OUTPUT = Path(__file__).parent / "output"
FINE_SAND = Material("fine-sand", normal_stiffness=2.1e5, shear_stiffness=1.05e5, friction_angle=30.0,
                     restitution=0.5)
GRAIN_DENSITY = 2650.0
RATIO = 0.8


def seep(bed, velocity: float, duration: float, output: Path, solid_operator: str = "auto") -> dict:
    """One run at the superficial velocity ``velocity`` [m/s] with the coupler's ``solid_operator``:
    geotech.seepage_state at its end."""
    outputs = (OutputSpec("particles", interval=duration / 4), OutputSpec("fields", interval=duration))
    scene = geotech.seepage_scene(bed, RATIO, velocity, material=FINE_SAND, solid_density=GRAIN_DENSITY,
                                  duration=duration, outputs=outputs)
    scene = scene.evolve(coupling=attrs.evolve(scene.coupling, options={**scene.coupling.options,
                                                                        "solid_operator": solid_operator}))
    sim = Simulation(scene)
    sim.run(output, overwrite=True, progress=False)
    return geotech.seepage_state(sim, bed)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="120 discs, q / q_c = 0.3, 0.8, 1.2")
    parser.add_argument("--solid-operator", default="auto",
                        help="the coupler's solid_operator (docs/imb_noble.md; default: the coupler's choice)")
    args = parser.parse_args(argv)
    count, fractions, duration = ((120, (0.8, 1.2), 0.15) if args.quick else
                                  (200, (0.6, 0.8, 0.9, 1.1, 1.2, 1.4), 0.3))
    OUTPUT.mkdir(exist_ok=True)
    bed = build_bed(width=math.sqrt(count) * 1.5e-4, count=count, sizes=UniformSizes(1e-4, 2e-4),
                    material=FINE_SAND, density=GRAIN_DENSITY, seed=1, periodic=True)
    i_c = geotech.critical_gradient(bed, GRAIN_DENSITY)
    print(f"bed: {bed.count} discs, d50 {bed.median_diameter() * 1e3:.4f} mm, porosity {bed.porosity:.4f}, "
          f"height {bed.surface * 1e3:.3f} mm; Terzaghi i_c = (1 - n)(rho_s / rho_f - 1) = {i_c:.4f}")
    # Kozeny-Carman overestimates k: 0.3 of its onset velocity is well below the onset
    start = 0.3 * geotech.kozeny_carman_onset(bed, RATIO, GRAIN_DENSITY)
    darcy = seep(bed, start, duration, OUTPUT / "fluidisation_q0.3.nc", args.solid_operator)
    onset = start * i_c / darcy["gradient"]
    print(f"Darcy's law at q = {start:.3e} m s-1: i = {darcy['gradient']:.4f}; it reaches i_c at q_c = {onset:.4e} "
          f"m s-1")
    print(f"{'q/q_c':>6} {'q [m/s]':>10} {'i':>7} {'i/i_c':>6} {'Darcy i/i_c':>11} {'rise [d50]':>10}")
    rows = [(start / onset, start, darcy)]
    print(f"{start / onset:6.2f} {start:10.4e} {darcy['gradient']:7.4f} {darcy['gradient'] / i_c:6.3f} "
          f"{start / onset:11.3f} {darcy['rise_d50']:+10.3f}")
    for fraction in fractions:
        state = seep(bed, fraction * onset, duration, OUTPUT / f"fluidisation_q{fraction:g}.nc", args.solid_operator)
        rows.append((fraction, fraction * onset, state))
        print(f"{fraction:6.2f} {fraction * onset:10.4e} {state['gradient']:7.4f} {state['gradient'] / i_c:6.3f} "
              f"{fraction:11.3f} {state['rise_d50']:+10.3f}")

    figure, (gradient_axis, rise_axis) = plt.subplots(1, 2, figsize=(10, 4.2))
    q = np.array([r[0] for r in rows])
    gradient_axis.plot(q, [r[2]["gradient"] / i_c for r in rows], "o", label="measured")
    line = np.linspace(0.0, q.max(), 2)
    gradient_axis.plot(line, line, "k--", label=f"Darcy's law, measured at q / q_c = {q[0]:.2f}")
    gradient_axis.axhline(1.0, color="C3", label="Terzaghi's critical gradient i_c")
    gradient_axis.set(xlabel="q / q_c", ylabel="i / i_c", title=f"hydraulic gradient across the bed (i_c = {i_c:.3f})")
    gradient_axis.legend(fontsize=8)
    rise_axis.plot(q, [r[2]["rise_d50"] for r in rows], "s-", color="C1")
    rise_axis.axvline(1.0, color="C3", lw=0.8)
    rise_axis.set(xlabel="q / q_c", ylabel="mean rise of the discs [d50]", title=f"after {duration:g} s")
    figure.tight_layout()
    figure.savefig(OUTPUT / "fluidisation.png", dpi=120)
    print(f"wrote {OUTPUT / 'fluidisation.png'}")


if __name__ == "__main__":
    main()
