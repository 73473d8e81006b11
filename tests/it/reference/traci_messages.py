#!/usr/bin/env python3
"""Prints the bytes SUMO's official Python client (`traci`) sends for a fixed list of
commands, one `name hex` line each, without any SUMO: the test suite compares cosim's
encoder with them byte for byte.
"""
import threading

import traci.constants as tc
from traci.connection import Connection


class Captured(Exception):
    pass


def capturing_connection():
    con = object.__new__(Connection)
    con._string = bytes()
    con._queue = []
    con._lock = threading.Lock()

    def send_exact():
        raise Captured(con._string)

    con._sendExact = send_exact
    return con


def message(call):
    con = capturing_connection()
    try:
        call(con)
    except Captured as sent:
        return sent.args[0]
    raise AssertionError("nothing was sent")


V, S = tc.CMD_SET_VEHICLE_VARIABLE, tc.INVALID_DOUBLE_VALUE
long_route = ["edge_%03d" % i for i in range(40)]
MESSAGES = {
    "get_version": lambda c: c._sendCmd(tc.CMD_GETVERSION, None, None),
    "close": lambda c: c._sendCmd(tc.CMD_CLOSE, None, None),
    "simulation_step": lambda c: c._sendCmd(tc.CMD_SIMSTEP, None, None, "D", 12.5),
    "set_order": lambda c: c._sendCmd(tc.CMD_SETORDER, None, None, "I", 2),
    "load": lambda c: c._sendCmd(tc.CMD_LOAD, None, None, "l", ["-c", "x.sumocfg", "--seed", "3"]),
    "vehicle_speed": lambda c: c._sendCmd(tc.CMD_GET_VEHICLE_VARIABLE, tc.VAR_SPEED, "ego"),
    "vehicle_id_list": lambda c: c._sendCmd(tc.CMD_GET_VEHICLE_VARIABLE, tc.TRACI_ID_LIST, ""),
    "vehicle_parameter": lambda c: c._sendCmd(tc.CMD_GET_VEHICLE_VARIABLE, tc.VAR_PARAMETER, "ego", "s", "has.ssm.device"),
    "simulation_time": lambda c: c._sendCmd(tc.CMD_GET_SIM_VARIABLE, tc.VAR_TIME, ""),
    "set_speed": lambda c: c._sendCmd(V, tc.VAR_SPEED, "ego", "d", 5.5),
    "set_speed_mode": lambda c: c._sendCmd(V, tc.VAR_SPEEDSETMODE, "ego", "i", 32),
    "change_lane": lambda c: c._sendCmd(V, tc.CMD_CHANGELANE, "ego", "tbd", 2, 1, 3.0),
    "slow_down": lambda c: c._sendCmd(V, tc.CMD_SLOWDOWN, "ego", "tdd", 2, 4.5, 1.0),
    "move_to_xy": lambda c: c._sendCmd(V, tc.MOVE_TO_XY, "ego", "tsidddbd", 7, "south_in", 0, 1.6, -60.0, 0.0, 1, 100.0),
    "add_full": lambda c: c._sendCmd(V, tc.ADD_FULL, "ego", "t" + 12 * "s" + "ii", 14, "ego_route", "ego", "now",
                                     "best", "140", "9", "current", "max", "current", "", "", "", 0, 0),
    "set_route": lambda c: c._sendCmd(V, tc.VAR_ROUTE, "ego", "l", ["south_in", "west_out"]),
    "set_route_long": lambda c: c._sendCmd(V, tc.VAR_ROUTE, "ego", "l", long_route),
    "set_color": lambda c: c._sendCmd(V, tc.VAR_COLOR, "ego", "c", (220, 30, 30, 255)),
    "set_parameter": lambda c: c._sendCmd(V, tc.VAR_PARAMETER, "ego", "tss", 2, "key", "value"),
    "remove": lambda c: c._sendCmd(V, tc.REMOVE, "ego", "b", 2),
    "route_add": lambda c: c._sendCmd(tc.CMD_SET_ROUTE_VARIABLE, tc.ADD, "r1", "l", ["a", "b", "c"]),
    "vtype_copy": lambda c: c._sendCmd(tc.CMD_SET_VEHICLETYPE_VARIABLE, tc.COPY, "car", "s", "car2"),
    "gui_offset": lambda c: c._sendCmd(tc.CMD_SET_GUI_VARIABLE, tc.VAR_VIEW_OFFSET, "View #0", "o", (10.0, -20.0)),
    "subscribe_vehicle": lambda c: c._subscribe(tc.CMD_SUBSCRIBE_VEHICLE_VARIABLE, S, S, "ego",
                                                [tc.VAR_POSITION, tc.VAR_SPEED], None),
    "subscribe_simulation": lambda c: c._subscribe(tc.CMD_SUBSCRIBE_SIM_VARIABLE, 0.0, 100.0, "",
                                                   [tc.VAR_COLLIDING_VEHICLES_IDS, tc.VAR_TIME], None),
    "subscribe_context": lambda c: c._subscribeContext(tc.CMD_SUBSCRIBE_VEHICLE_CONTEXT, S, S, "ego",
                                                       tc.CMD_GET_VEHICLE_VARIABLE, 180.0,
                                                       [tc.VAR_POSITION, tc.VAR_SPEED, tc.VAR_ANGLE]),
    "filter_lanes": lambda c: c._addSubscriptionFilter(tc.FILTER_TYPE_LANES, [0, 1, -1]),
    "filter_downstream": lambda c: c._addSubscriptionFilter(tc.FILTER_TYPE_DOWNSTREAM_DIST, 50.0),
    "filter_upstream": lambda c: c._addSubscriptionFilter(tc.FILTER_TYPE_UPSTREAM_DIST, 20.0),
    "filter_vtype": lambda c: c._addSubscriptionFilter(tc.FILTER_TYPE_VTYPE, ["car", "anomalous"]),
}

for name, call in MESSAGES.items():
    print(name, message(call).hex())
