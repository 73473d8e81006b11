<?xml version="1.0" encoding="UTF-8"?>
<!-- Demand: one flow per arm, each vehicle drawing its destination uniformly from the other
     three arms (route distributions) and its driver from the vType distribution "traffic"
     (vtypes.add.xml). Probabilities are insertions per second: 0.06 on every arm (216 veh/h
     per arm, 0.24 veh/s in all). The minor arms (north, and south where the ego starts) limit
     it: with equal flows on all arms and SUMO's gap acceptance they keep up to about 0.08 veh/s
     each. At 0.06 the queue at the south stop line reaches past the ego's start (40 m back) 4%
     of the time (18% at 0.07); with the study's 0.15 per arm (0.6 veh/s) the minor arms get
     only 0.01-0.03 veh/s across the main road and their insertion queues grow without end.
     Scale it all with SUMO's scale option (scenario traffic.density); above about 1.25 the
     minor arms back up. -->
<routes>
    <routeDistribution id="from_east">
        <route id="east_to_north" edges="east_in north_out" probability="1"/>
        <route id="east_to_west" edges="east_in west_out" probability="1"/>
        <route id="east_to_south" edges="east_in south_out" probability="1"/>
    </routeDistribution>
    <routeDistribution id="from_north">
        <route id="north_to_east" edges="north_in east_out" probability="1"/>
        <route id="north_to_west" edges="north_in west_out" probability="1"/>
        <route id="north_to_south" edges="north_in south_out" probability="1"/>
    </routeDistribution>
    <routeDistribution id="from_west">
        <route id="west_to_east" edges="west_in east_out" probability="1"/>
        <route id="west_to_north" edges="west_in north_out" probability="1"/>
        <route id="west_to_south" edges="west_in south_out" probability="1"/>
    </routeDistribution>
    <routeDistribution id="from_south">
        <route id="south_to_east" edges="south_in east_out" probability="1"/>
        <route id="south_to_north" edges="south_in north_out" probability="1"/>
        <route id="south_to_west" edges="south_in west_out" probability="1"/>
    </routeDistribution>
    <flow id="east" type="traffic" route="from_east" begin="0" end="86400" probability="0.06" departLane="best" departSpeed="max"/>
    <flow id="north" type="traffic" route="from_north" begin="0" end="86400" probability="0.06" departLane="best" departSpeed="max"/>
    <flow id="west" type="traffic" route="from_west" begin="0" end="86400" probability="0.06" departLane="best" departSpeed="max"/>
    <flow id="south" type="traffic" route="from_south" begin="0" end="86400" probability="0.06" departLane="best" departSpeed="max"/>
</routes>
