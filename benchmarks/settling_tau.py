"""Terminal velocity of a settling disc at several relaxation times, against Faxen's: does a moving disc's drag
move with tau? The settling case of hybrid2d_imb_noble.cases (walls 4 d apart, Re = 1, diffusive scaling at each
tau), run for 20 Stokes relaxation times; the terminal velocity is the displacement over the last 8 divided by the
time (so that the ripple of the disc crossing cells averages out), over Faxen's.

    python benchmarks/settling_tau.py CELLS TAU [TAU ...] [--fluid lbm_trt] [--ratio 1.5]
                                      [--solid-operator odd_bounce_reset]

prints U / U_Faxen per tau and the spread over tau (docs/imb_noble.md, "Moving discs")."""

import argparse
import time

import attrs
import numpy as np
from hybrid2d_imb_noble.cases import SETTLING, settled_velocity, settling_scene


def terminal_velocity(cells: int, tau: float, fluid: str, ratio: float, operator: str) -> float:
    """U / U_Faxen of the settling case at ``tau`` (module docstring)."""
    case = dict(SETTLING, tau=tau, density_ratio=ratio)
    scene = settling_scene(cells, case=case, relaxation_times=20.0).evolve(outputs=())
    options = {} if operator == "auto" else {"solid_operator": operator}
    scene = scene.evolve(coupling=attrs.evolve(scene.coupling, options=options)).with_fluid_solver(fluid)
    return settled_velocity(scene, case)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cells", type=int, help="cells per diameter")
    parser.add_argument("taus", type=float, nargs="+")
    parser.add_argument("--fluid", default="lbm_trt")
    parser.add_argument("--ratio", type=float, default=1.5, help="density ratio of disc to fluid")
    parser.add_argument("--solid-operator", default="odd_bounce_reset", help="coupling.options.solid_operator")
    args = parser.parse_args()
    values = []
    for tau in args.taus:
        started = time.perf_counter()
        values.append(terminal_velocity(args.cells, tau, args.fluid, args.ratio, args.solid_operator))
        print(f"{args.solid_operator}, {args.fluid}, d = {args.cells}, ratio {args.ratio}, tau = {tau}: "
              f"U / U_Faxen = {values[-1]:.4f} ({time.perf_counter() - started:.0f} s)", flush=True)
    print(f"spread over tau: {np.ptp(values) / np.mean(values):.2%}")


if __name__ == "__main__":
    main()
