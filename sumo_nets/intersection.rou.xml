<?xml version="1.0" encoding="UTF-8"?>
<!-- Demand: one flow per arm, each vehicle drawing its destination uniformly from the other
     three arms (route distributions) and its driver from the vType distribution "traffic"
     (intersection.vtypes.add.xml). Probabilities are insertions per second: the study's 0.15 on
     every arm (540 veh/h per arm, 0.6 veh/s in all), which the junction carries with the
     drivers of intersection.vtypes.add.xml (0.14-0.15 veh/s on every arm over an hour).
     Scale it all with SUMO's scale option (scenario traffic.density). -->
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
    <flow id="east" type="traffic" route="from_east" begin="0" end="86400" probability="0.15" departLane="best" departSpeed="max"/>
    <flow id="north" type="traffic" route="from_north" begin="0" end="86400" probability="0.15" departLane="best" departSpeed="max"/>
    <flow id="west" type="traffic" route="from_west" begin="0" end="86400" probability="0.15" departLane="best" departSpeed="max"/>
    <flow id="south" type="traffic" route="from_south" begin="0" end="86400" probability="0.15" departLane="best" departSpeed="max"/>
</routes>
