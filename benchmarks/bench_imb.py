"""Speed of the imb_noble coupling: coupled MLUPS relative to the same lattice without particles, in one run.

    python benchmarks/bench_imb.py [--size 1024] [--steps 40] [--repeat 3] [--quick] [--pieces] [--cpu]
    python benchmarks/bench_imb.py --scenes

Cases (periodic lattice, water, tau = 0.8, discs of d = 10 cells, free, no gravity, one DEM substep per step):
fluid alone; 1 disc; 1,000 discs (about 8 % of the area at 1024^2). Then the cost of the coupling phases
(map + exchange + DEM) for the same 100 discs on two lattice sizes, to show that it grows with the covered cells,
not with the lattice. Each figure is the median over repeats of the wall time per step of that phase. The run's
start time (UTC) and the load average before and after it are printed, to say whether the machine was quiet.
``--repeat N`` times the fluid alone and each coupled case in N fresh simulations, alternately, and prints the
ratio of each pair and their median: the same code ran up to 10 % faster or slower from one simulation to the
next (its arrays' memory, not the load of the machine), so one pair alone can mislead.
``--pieces`` adds the 1,000-disc case split into the calls of the coupler and of the fluid, each repeated alone.
``--scenes`` instead times whole steps of three small coupled scenes of the validation cases (hybrid2d_imb_noble.cases:
the dragged disc, the settling disc at d = 20, the Turek channel with a fixed disc at d = 20), where the
boundaries and the serial kernels of small maps matter.
``--cpu`` runs on one thread and times with that thread's CPU time instead of the wall clock: on a loaded machine
it leaves out the time the process waited for a core (not the slowdown of sharing caches and memory with others).
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
import statistics
import time

import numpy as np
from hybrid2d_core import Coupling, Disc, Domain, Fluid, Material, Particles, Run, Scene
from hybrid2d_core.scheduler import Simulation
from hybrid2d_imb_noble import coupler as imb_coupler
from hybrid2d_imb_noble import kernels as imb_kernels

SOFT = Material("default", normal_stiffness=1e-3, shear_stiffness=5e-4)
#: The clock of every figure: the wall clock, or the main thread's CPU time with --cpu.
clock = time.perf_counter


def scene(size: int, discs: int, seed: int = 0) -> Scene:
    """A periodic size x size lattice (dx = 1 mm) with ``discs`` discs of 10 cells on a jittered grid."""
    dx, nu, tau = 1e-3, 1e-6, 0.8
    fluid = Fluid(density=1000.0, viscosity=nu, dx=dx, tau=tau, initial_velocity=(1e-4, 0.0))
    domain = Domain(size=(size * dx, size * dx), periodic=(True, True))
    if discs == 0:
        return Scene(domain=domain, run=Run(steps=1), fluid=fluid)
    rng = np.random.default_rng(seed)
    per_side = math.ceil(math.sqrt(discs))
    spacing = size / per_side
    slots = rng.permutation(per_side * per_side)[:discs]
    radius = 5.0
    jitter = max(0.0, 0.5 * spacing - radius - 1.0)
    centres = [((s % per_side + 0.5) * spacing + rng.uniform(-jitter, jitter),
                (s // per_side + 0.5) * spacing + rng.uniform(-jitter, jitter)) for s in slots]
    particles = Particles(discs=tuple(Disc(position=(x * dx, y * dx), radius=radius * dx, density=2000.0)
                                      for x, y in centres), materials=(SOFT,), gravity=(0.0, 0.0))
    return Scene(domain=domain, run=Run(steps=1), fluid=fluid, particles=particles, coupling=Coupling())


def phase_times(sim: Simulation, steps: int) -> dict[str, float]:
    """Median seconds per step of each phase, over ``steps`` steps (after two warm-up steps)."""
    phases = {"fluid": sim.fluid.step}
    if sim.coupler is not None:
        dt_p = sim.dt_particles
        phases = {"map": sim.coupler.map_particles, "fluid": sim.fluid.step, "exchange": sim.coupler.exchange,
                  "particles": lambda: [sim.particles.step(dt_p) for _ in range(sim.n_sub)]}
    samples = {name: [] for name in phases}
    for step in range(steps + 2):
        for name, phase in phases.items():
            start = clock()
            phase()
            if step >= 2:
                samples[name].append(clock() - start)
    return {name: statistics.median(values) for name, values in samples.items()}


def median_time(call, repeats: int) -> float:
    """Median seconds of ``call()`` over ``repeats`` calls, after two warm-up calls."""
    call()
    call()
    samples = []
    for _ in range(repeats):
        start = clock()
        call()
        samples.append(clock() - start)
    return statistics.median(samples)


def pieces(sim: Simulation, repeats: int) -> list[tuple[str, str, float]]:
    """(call, owner, median seconds) of every call of a coupled step, each repeated alone on the state after
    three steps. The fluid is handed the cells of two consecutive steps in turn, which differ by a few dozen
    cells, as in a run."""
    coupler, fluid = sim.coupler, sim.fluid
    tau = float(fluid.relaxation_time)
    maps = []
    for steps in (3, 1):
        sim.advance(steps)
        m = coupler.cell_map
        weight, solid_velocity = np.empty(m.cells.size), np.empty((2, m.cells.size))
        imb_kernels.cell_coupling(m.cell_start, m.disc, m.fraction, m.arm, coupler._disc_velocity,
                                  coupler._disc_spin, tau, imb_kernels.WEIGHT_NOBLE, weight, solid_velocity)
        maps.append((m.cells.copy(), weight, solid_velocity))
    state = sim.particles.state()
    position = coupler.units.to_lattice(np.asarray(state["position"], dtype=float), "length")
    radius = coupler.units.to_lattice(np.asarray(state["radius"], dtype=float), "length")
    m = coupler.cell_map
    space = imb_coupler.Workspace()
    exchange = np.ascontiguousarray(fluid.coupled_exchange())
    turn = [0]

    def hand_the_other_cells():
        turn[0] = 1 - turn[0]
        fluid.set_coupled_cells(*maps[turn[0]], "noble")

    calls = [
        ("build_cell_map (fractions, grouping)", "imb_noble",
         lambda: imb_coupler.build_cell_map(position, radius, fluid.shape, (True, True), imb_kernels.EXACT, 4,
                                            coupler._scratch, space)),
        ("cell_coupling (B, solid velocity)", "imb_noble",
         lambda: imb_kernels.cell_coupling(m.cell_start, m.disc, m.fraction, m.arm, coupler._disc_velocity,
                                           coupler._disc_spin, tau, imb_kernels.WEIGHT_NOBLE, *maps[1][1:],
                                           m.disc_start)),
        ("fluid.set_coupled_cells (new cells)", "lbm_bgk", hand_the_other_cells),
        ("fluid.step with the coupled cells", "lbm_bgk", fluid.step),
        ("load_per_disc", "imb_noble",
         lambda: imb_kernels.load_per_disc(m.cell_start, m.disc, m.fraction, m.arm, exchange,
                                           sim.particles.count, m.disc_start)),
    ]
    timed = [(name, owner, median_time(call, repeats)) for name, owner, call in calls]
    fluid.set_coupled_cells(*maps[1], "noble")
    return timed


def scene_times(blocks: int = 7, steps: int = 200) -> list[tuple[str, float]]:
    """(scene, median seconds per step over ``blocks`` blocks of ``steps`` steps, after 20 warm-up steps) of the
    small coupled scenes of ``--scenes``."""
    from hybrid2d_imb_noble import cases

    scenes = (("dragged disc, 200 x 60, d = 12", cases.dragged_disc()),
              ("settling disc, d = 20", cases.settling_scene(20)),
              ("Turek channel, fixed disc, d = 20", cases.turek_channel(20, coupled=True)))
    results = []
    for name, case in scenes:
        sim = Simulation(case)
        sim.advance(20)
        samples = []
        for _ in range(blocks):
            start = clock()
            sim.advance(steps)
            samples.append((clock() - start) / steps)
        results.append((name, statistics.median(samples)))
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", type=int, default=1024)
    parser.add_argument("--steps", type=int, default=40)
    parser.add_argument("--repeat", type=int, default=3, help="fresh simulations per case (median of the ratios)")
    parser.add_argument("--quick", action="store_true", help="256^2, 10 steps (a smoke run)")
    parser.add_argument("--pieces", action="store_true", help="also time each call of the 1,000-disc step alone")
    parser.add_argument("--cpu", action="store_true", help="one thread, timed by its CPU time (a loaded machine)")
    parser.add_argument("--scenes", action="store_true", help="only the small coupled scenes, whole steps")
    args = parser.parse_args()
    size, steps = (256, 10) if args.quick else (args.size, args.steps)
    cells = size * size
    import numba

    global clock
    if args.cpu:
        numba.set_num_threads(1)
        clock = time.thread_time
    started = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    print(f"{started}, load average {_load()}")
    timing = f"numba threads {numba.get_num_threads()}, {'CPU time of the main thread' if args.cpu else 'wall clock'}"
    if args.scenes:
        print(f"small coupled scenes, whole steps, {timing}")
        for name, seconds in scene_times():
            print(f"  {name:<36} {seconds * 1e6:8.1f} us/step")
        print(f"load average at the end {_load()}")
        return
    print(f"lattice {size} x {size}, {steps} steps per case, {args.repeat} fresh simulations per case, {timing}")
    print(f"{'discs':>6} {'covered':>8} {'alone':>8} {'map':>8} {'fluid':>8} {'exchange':>9} {'DEM':>8} "
          f"{'total':>8} {'MLUPS':>7} {'vs fluid':>8}")
    for count in (1, 1000 if size >= 512 else 100):
        ratios = []
        for _ in range(args.repeat):
            base = phase_times(Simulation(scene(size, 0)), steps)["fluid"]
            sim = Simulation(scene(size, count))
            t = phase_times(sim, steps)
            total = sum(t.values())
            ratios.append(base / total)
            print(f"{count:>6} {sim.coupler.cell_map.cells.size:>8} {base * 1e3:8.2f} {t['map'] * 1e3:8.2f} "
                  f"{t['fluid'] * 1e3:8.2f} {t['exchange'] * 1e3:9.2f} {t['particles'] * 1e3:8.2f} "
                  f"{total * 1e3:8.2f} {cells / total / 1e6:7.1f} {base / total:8.1%}")
            del sim
        print(f"{count:>6} discs: median of the {len(ratios)} ratios {statistics.median(ratios):.1%} "
              f"(from {min(ratios):.1%} to {max(ratios):.1%})")
    print("coupling cost (map + exchange + DEM) of the same 100 discs on two lattices:")
    for side in (size // 2, size):
        sim = Simulation(scene(side, 100))
        t = phase_times(sim, steps)
        coupling = t["map"] + t["exchange"] + t["particles"]
        print(f"  {side:>5} x {side:<5} covered {sim.coupler.cell_map.cells.size:>6} cells: "
              f"{coupling * 1e3:7.3f} ms/step ({coupling / sim.coupler.cell_map.cells.size * 1e9:6.1f} ns per "
              f"covered cell); fluid {t['fluid'] * 1e3:7.2f} ms/step")
    if args.pieces:
        count = 1000 if size >= 512 else 100
        print(f"the {count}-disc step call by call (median of {steps} calls each):")
        for name, owner, seconds in pieces(Simulation(scene(size, count)), steps):
            print(f"  {name:<40} {owner:<10} {seconds * 1e3:8.2f} ms")
    print(f"load average at the end {_load()}")


def _load() -> str:
    """The 1, 5 and 15 minute load averages."""
    return " ".join(f"{value:.2f}" for value in os.getloadavg())


if __name__ == "__main__":
    main()
