<?xml version="1.0" encoding="UTF-8"?>
<!-- Demand: one flow per arm, each vehicle drawing its exit uniformly from the other three
     arms (route distributions) and its driver from the vType distribution "traffic"
     (vtypes.add.xml). Probabilities are insertions per second: 0.16 on the east, north and west
     arms (576 veh/h), 0.06 on the south arm where the ego starts (0.54 veh/s in all).
     Calibrated so that 2.5 s after a 30 s warm-up (when the ego, inserted 20 m before the yield
     line at 8 m/s, reaches it) 3 to 5 vehicles are on the ring within 50 m of the end of
     south_in in a typical episode: seeds 1-60 give a mean of 3.7, a median of 4, 10th and 90th
     percentiles 2 and 5. Over an hour no arm's insertions fall behind. Scale it all with SUMO's
     scale option (scenario traffic.density). -->
<routes>
    <routeDistribution id="from_east">
        <route id="east_to_north" edges="east_in ring_east_north north_out" probability="1"/>
        <route id="east_to_west" edges="east_in ring_east_north ring_north_west west_out" probability="1"/>
        <route id="east_to_south" edges="east_in ring_east_north ring_north_west ring_west_south south_out" probability="1"/>
    </routeDistribution>
    <routeDistribution id="from_north">
        <route id="north_to_east" edges="north_in ring_north_west ring_west_south ring_south_east east_out" probability="1"/>
        <route id="north_to_west" edges="north_in ring_north_west west_out" probability="1"/>
        <route id="north_to_south" edges="north_in ring_north_west ring_west_south south_out" probability="1"/>
    </routeDistribution>
    <routeDistribution id="from_west">
        <route id="west_to_east" edges="west_in ring_west_south ring_south_east east_out" probability="1"/>
        <route id="west_to_north" edges="west_in ring_west_south ring_south_east ring_east_north north_out" probability="1"/>
        <route id="west_to_south" edges="west_in ring_west_south south_out" probability="1"/>
    </routeDistribution>
    <routeDistribution id="from_south">
        <route id="south_to_east" edges="south_in ring_south_east east_out" probability="1"/>
        <route id="south_to_north" edges="south_in ring_south_east ring_east_north north_out" probability="1"/>
        <route id="south_to_west" edges="south_in ring_south_east ring_east_north ring_north_west west_out" probability="1"/>
    </routeDistribution>
    <flow id="east" type="traffic" route="from_east" begin="0" end="86400" probability="0.16" departLane="best" departSpeed="max"/>
    <flow id="north" type="traffic" route="from_north" begin="0" end="86400" probability="0.16" departLane="best" departSpeed="max"/>
    <flow id="west" type="traffic" route="from_west" begin="0" end="86400" probability="0.16" departLane="best" departSpeed="max"/>
    <flow id="south" type="traffic" route="from_south" begin="0" end="86400" probability="0.06" departLane="best" departSpeed="max"/>
</routes>
