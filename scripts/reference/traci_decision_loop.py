#!/usr/bin/env python3
"""The decision loop of cosim's TraCI benchmark, in SUMO's official Python `traci` client.

    .venv/bin/python scripts/reference/traci_decision_loop.py ARGS_FILE DECISIONS [--windowed] [--libsumo]

Episodes as cosim runs them: load the simulation (SUMO arguments from ARGS_FILE), warm up
30 s, insert the ego 60 m south of the junction, subscribe to the vehicles within 180 m of it
(the 9 variables cosim's backends report) and to the step's colliding and arrived vehicles; then up
to 13 decisions of one second each (setSpeed, then simulationStep to the next second, then the
subscription results). Prints the seconds spent in decisions only (loading and warm-up are not
timed), for DECISIONS decisions in all.

SUMO evaluates every subscription after every internal step, so a context subscription costs
ten evaluations per one-second decision. With --windowed the context is subscribed anew each
decision for that decision's end alone (begin = end = the target time): two evaluations.
With --libsumo the same loop runs on SUMO's in-process libsumo module instead of TraCI.
"""
import os
import sys
import time

import traci.constants as tc

if "--libsumo" in sys.argv[3:]:
    import libsumo as traci
else:
    import traci

WARMUP_S, DECISIONS_PER_EPISODE, RANGE_M = 30.0, 13, 180.0
# The variables cosim's backends report of every vehicle (backend::VEHICLE_VARS).
CONTEXT_VARS = [tc.VAR_POSITION, tc.VAR_SPEED, tc.VAR_ANGLE, tc.VAR_LANE_ID, tc.VAR_LANE_INDEX,
                tc.VAR_LANEPOSITION, tc.VAR_LENGTH, tc.VAR_WIDTH, tc.VAR_DISTANCE]
SPEEDS = [0.0, 4.5, 9.0]


def subscribe_context(begin=tc.INVALID_DOUBLE_VALUE, end=tc.INVALID_DOUBLE_VALUE):
    traci.vehicle.subscribeContext("ego", tc.CMD_GET_VEHICLE_VARIABLE, RANGE_M, CONTEXT_VARS, begin, end)


def start_episode(args, seed, windowed):
    traci.load(args + ["--seed", str(seed)])
    traci.simulationStep(WARMUP_S)
    traci.route.add("ego_route", ["south_in", "west_out"])
    traci.vehicle.add("ego", "ego_route", typeID="ego", departPos="140", departSpeed="9")
    traci.simulationStep()
    if not windowed:
        subscribe_context()
    traci.simulation.subscribe([tc.VAR_COLLIDING_VEHICLES_IDS, tc.VAR_ARRIVED_VEHICLES_IDS])
    return traci.simulation.getTime()


def main():
    args_file, decisions = sys.argv[1], int(sys.argv[2])
    windowed = "--windowed" in sys.argv[3:]
    with open(args_file, encoding="utf-8") as f:
        args = [line.rstrip("\n") for line in f if line.strip()]
    base = [a for i, a in enumerate(args) if a != "--seed" and (i == 0 or args[i - 1] != "--seed")]
    home = os.environ.get("SUMO_HOME")
    traci.start([os.path.join(home, "bin", "sumo") if home else "sumo"] + args)
    timed, done, seed = 0.0, 0, 1
    while done < decisions:
        now = start_episode(base, seed, windowed)
        seed += 1
        for k in range(DECISIONS_PER_EPISODE):
            if done >= decisions:
                break
            t0 = time.perf_counter()
            traci.vehicle.setSpeed("ego", SPEEDS[k % 3])
            now += 1.0
            if windowed:
                subscribe_context(now, now)
            traci.simulationStep(now)
            context = traci.vehicle.getContextSubscriptionResults("ego")
            events = traci.simulation.getSubscriptionResults()
            timed += time.perf_counter() - t0
            done += 1
            if not context or "ego" in events.get(tc.VAR_ARRIVED_VEHICLES_IDS, ()):
                break
    traci.close()
    print(timed)


main()
