#!/usr/bin/env python3
"""The reference for `cosim trace`: the same trace recorded by SUMO's official Python `traci`
client, started with exactly the SUMO arguments that cosim wrote beside its own trace.

    .venv/bin/python scripts/reference/traci_trace.py trace.sumo-args.txt STEPS out.csv

Rows: step,time,id,x,y,speed,angle,lane for every vehicle in the net after every step,
vehicles sorted by id, floats at full precision (repr).
"""
import os
import sys

import traci


def main():
    args_file, steps, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    with open(args_file, encoding="utf-8") as f:
        args = [line.rstrip("\n") for line in f if line.strip()]
    home = os.environ.get("SUMO_HOME")
    sumo = os.path.join(home, "bin", "sumo") if home else "sumo"
    traci.start([sumo] + args)
    rows = []
    for step in range(1, steps + 1):
        traci.simulationStep()
        time = traci.simulation.getTime()
        for vid in sorted(traci.vehicle.getIDList()):
            x, y = traci.vehicle.getPosition(vid)
            rows.append(",".join([
                str(step), repr(time), vid, repr(x), repr(y),
                repr(traci.vehicle.getSpeed(vid)), repr(traci.vehicle.getAngle(vid)),
                traci.vehicle.getLaneID(vid),
            ]))
    traci.close()
    with open(out, "w", encoding="utf-8") as f:
        f.write("step,time,id,x,y,speed,angle,lane\n")
        f.write("".join(row + "\n" for row in rows))


main()
