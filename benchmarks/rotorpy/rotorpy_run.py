"""Time RotorPy on a 10 s flight at its default settings (issue 5).

RotorPy's standard case: the Hummingbird, its SE3 (geometric) controller at sim_rate = 100 Hz
(the rate at which control is updated and scipy's RK45 integrates each step), a 1 m circle in the x-y plane at 0.2 Hz (`ThreeDCircularTraj`).
Prints one JSON line: {"sim_s": 10.0, "wall_s": [...], "steps": N}.
"""
import json
import sys
import time

import numpy as np
from rotorpy.controllers.quadrotor_control import SE3Control
from rotorpy.environments import Environment
from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
from rotorpy.vehicles.hummingbird_params import quad_params
from rotorpy.vehicles.multirotor import Multirotor


def once(t_final: float) -> float:
    x0 = {
        "x": np.array([1.0, 0.0, 0.0]),
        "v": np.zeros(3),
        "q": np.array([0, 0, 0, 1.0]),
        "w": np.zeros(3),
        "wind": np.zeros(3),
        "rotor_speeds": np.ones(4) * 1788.53,
    }
    env = Environment(
        vehicle=Multirotor(quad_params, initial_state=x0),
        controller=SE3Control(quad_params),
        trajectory=ThreeDCircularTraj(radius=np.array([1.0, 1.0, 0.0]), freq=np.array([0.2, 0.2, 0.0])),
        sim_rate=100,
    )
    start = time.perf_counter()
    env.run(t_final=t_final, terminate=False, plot=False, animate_bool=False, verbose=False)
    return time.perf_counter() - start


def main() -> None:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    t_final = 10.0
    walls = [once(t_final) for _ in range(repeats)]
    print(json.dumps({"sim_s": t_final, "wall_s": walls, "steps": int(t_final * 100)}))


if __name__ == "__main__":
    main()
