#!/usr/bin/env python3
"""The decision loop of cosim's benchmark, in SUMO's official Python `traci` client.

    .venv/bin/python scripts/reference/traci_decision_loop.py ARGS_FILE DECISIONS
        [--context standing|ahead|after] [--libsumo] [--sumo-seeds S1,S2,...]
        [--route E1,E2] [--depart-pos M] [--depart-speed V] [--start-speed V] [--clearance M]

Episodes as cosim's environment starts them (cosim bench passes the scenario's figures): load
the simulation (SUMO arguments from ARGS_FILE, the next SUMO seed of --sumo-seeds), warm up
30 s, remove the vehicles within --clearance of the ego's start on its first edge, insert the
ego there, step until it has departed, drop its safe speed and right of way (speed mode 38,
lane-change mode 1) and set its start target speed, step once; the step's events (the five
simulation variables cosim's backends report) are subscribed. Then up to 13 decisions of one
second each:
setSpeed, simulationStep to the next second, and the vehicles within 180 m of the ego (a
context subscription with the 9 variables cosim's backends report) with the step's events.
(cosim's TraCI backend reads the events with getters batched into one message after the
step, which costs SUMO less than a subscription evaluated after every internal step; one
message per call, Python's traci has no such batch, and five getters would cost it five
round trips.)

Prints the seconds spent in decisions only (loading and warm-up are not timed), for DECISIONS
decisions in all, and with TraCI the SUMO process's CPU seconds in those decisions (read from
/proc outside the timed spans; -1 where it cannot be read).

SUMO evaluates a subscription as it is made and after every internal step. --context says
when the context is subscribed:
  standing  once per episode, for good: ten evaluations per one-second decision;
  ahead     before each step, for the step's end alone (begin = end = target): two;
  after     after each step, for that moment alone (begin = end = now), its immediate
            answer being the result: one. This is what cosim's backends do (the default).
With --libsumo the same loop runs on SUMO's in-process libsumo module instead of TraCI.
"""
import argparse
import os
import time

import traci.constants as tc

parser = argparse.ArgumentParser()
parser.add_argument("args_file")
parser.add_argument("decisions", type=int)
parser.add_argument("--context", choices=["standing", "ahead", "after"], default="after")
parser.add_argument("--libsumo", action="store_true")
parser.add_argument("--sumo-seeds", default="", help="SUMO seeds of the episodes, in order (default 1, 2, ...)")
parser.add_argument("--route", default="south_in,west_out")
parser.add_argument("--depart-pos", type=float, default=149.0)
parser.add_argument("--depart-speed", type=float, default=9.0)
parser.add_argument("--start-speed", type=float, default=9.0, help="the ego's first target speed")
parser.add_argument("--clearance", type=float, default=20.0)
parser.add_argument("--step-length", type=float, default=0.1)
options = parser.parse_args()

if options.libsumo:
    import libsumo as traci
else:
    import traci

WARMUP_S, DECISIONS_PER_EPISODE, RANGE_M, MAX_INSERTION_WAIT_S = 30.0, 13, 180.0, 60.0
# The ego's speed mode (acceleration limits kept, safe speed and right of way dropped) and
# lane-change mode, as cosim's environment sets them (env::EGO_SPEED_MODE, EGO_LANE_CHANGE_MODE).
EGO_SPEED_MODE, EGO_LANE_CHANGE_MODE = 0b100110, 0b01
# What cosim's backends subscribe to (backend::VEHICLE_VARS and backend::EVENT_VARS).
CONTEXT_VARS = [tc.VAR_POSITION, tc.VAR_SPEED, tc.VAR_ANGLE, tc.VAR_LANE_ID, tc.VAR_LANE_INDEX,
                tc.VAR_LANEPOSITION, tc.VAR_LENGTH, tc.VAR_WIDTH, tc.VAR_DISTANCE]
EVENT_VARS = [tc.VAR_TIME, tc.VAR_DEPARTED_VEHICLES_IDS, tc.VAR_ARRIVED_VEHICLES_IDS,
              tc.VAR_COLLIDING_VEHICLES_IDS, tc.VAR_TELEPORT_STARTING_VEHICLES_IDS]
SPEEDS = [0.0, 4.5, 9.0]


def sumo_cpu_seconds():
    """The CPU time the SUMO process has used so far, or None (libsumo, or no /proc)."""
    process = getattr(traci.getConnection(), "_process", None) if hasattr(traci, "getConnection") else None
    try:
        with open(f"/proc/{process.pid}/schedstat", encoding="ascii") as f:
            return int(f.read().split()[0]) / 1e9
    except (AttributeError, OSError, ValueError, IndexError):
        return None


def subscribe_context(begin=tc.INVALID_DOUBLE_VALUE, end=tc.INVALID_DOUBLE_VALUE):
    traci.vehicle.subscribeContext("ego", tc.CMD_GET_VEHICLE_VARIABLE, RANGE_M, CONTEXT_VARS, begin, end)


def start_episode(args, sumo_seed):
    """The episode's start, untimed; the simulated time after it, or None (no start)."""
    traci.load(args + ["--seed", str(sumo_seed)])
    traci.simulation.subscribe(EVENT_VARS)
    traci.simulationStep(WARMUP_S)
    route = options.route.split(",")
    for v in traci.vehicle.getIDList():
        if traci.vehicle.getRoadID(v) == route[0] and abs(traci.vehicle.getLanePosition(v) - options.depart_pos) < options.clearance:
            traci.vehicle.remove(v)
    traci.route.add("ego_route", route)
    traci.vehicle.add("ego", "ego_route", typeID="ego", departLane="first", departPos=str(options.depart_pos),
                      departSpeed=str(options.depart_speed))
    now = traci.simulation.getTime()
    deadline = now + MAX_INSERTION_WAIT_S
    while True:
        traci.simulationStep(now + options.step_length)
        now = traci.simulation.getTime()
        if "ego" in traci.simulation.getSubscriptionResults().get(tc.VAR_DEPARTED_VEHICLES_IDS, ()):
            break
        if now >= deadline:
            return None
    traci.vehicle.setSpeedMode("ego", EGO_SPEED_MODE)
    traci.vehicle.setLaneChangeMode("ego", EGO_LANE_CHANGE_MODE)
    traci.vehicle.setSpeed("ego", options.start_speed)
    if options.context == "standing":
        subscribe_context()
    traci.simulationStep(now + options.step_length)
    return traci.simulation.getTime()


def decide(k, now):
    """One decision; whether the ego is still there."""
    traci.vehicle.setSpeed("ego", SPEEDS[k % 3])
    if options.context == "ahead":
        subscribe_context(now, now)
    traci.simulationStep(now)
    events = traci.simulation.getSubscriptionResults()
    if "ego" in events.get(tc.VAR_ARRIVED_VEHICLES_IDS, ()):
        return False
    if options.context == "after":
        subscribe_context(now, now)
    return bool(traci.vehicle.getContextSubscriptionResults("ego"))


def main():
    with open(options.args_file, encoding="utf-8") as f:
        args = [line.rstrip("\n") for line in f if line.strip()]
    base = [a for i, a in enumerate(args) if a != "--seed" and (i == 0 or args[i - 1] != "--seed")]
    home = os.environ.get("SUMO_HOME")
    traci.start([os.path.join(home, "bin", "sumo") if home else "sumo"] + args)
    seeds = [int(s) for s in options.sumo_seeds.split(",") if s] or None
    timed, sumo_cpu, done, episode = 0.0, 0.0, 0, 0
    while done < options.decisions:
        now = start_episode(base, seeds[episode % len(seeds)] if seeds else episode + 1)
        episode += 1
        if now is None:
            continue
        for k in range(DECISIONS_PER_EPISODE):
            if done >= options.decisions:
                break
            cpu_before = sumo_cpu_seconds()
            t0 = time.perf_counter()
            now += 1.0
            present = decide(k, now)
            timed += time.perf_counter() - t0
            cpu_after = sumo_cpu_seconds()
            known = None not in (sumo_cpu, cpu_before, cpu_after)
            sumo_cpu = sumo_cpu + cpu_after - cpu_before if known else None
            done += 1
            if not present:
                break
    traci.close()
    print(timed, -1 if sumo_cpu is None else sumo_cpu)


main()
