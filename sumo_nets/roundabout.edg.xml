<?xml version="1.0" encoding="UTF-8"?>
<!-- Ring: two lanes, counter-clockwise (right-hand traffic), 40 km/h, drawn as 10-degree arcs.
     Arms: one lane each way, 60 km/h. The <roundabout> element gives circulating traffic
     priority over entering traffic at every ring junction. -->
<edges>
    <edge id="ring_south_east" from="r_south" to="r_east" priority="3" numLanes="2" speed="11.11"
          shape="0.00,-25.00 4.34,-24.62 8.55,-23.49 12.50,-21.65 16.07,-19.15 19.15,-16.07 21.65,-12.50 23.49,-8.55 24.62,-4.34 25.00,0.00"/>
    <edge id="ring_east_north" from="r_east" to="r_north" priority="3" numLanes="2" speed="11.11"
          shape="25.00,0.00 24.62,4.34 23.49,8.55 21.65,12.50 19.15,16.07 16.07,19.15 12.50,21.65 8.55,23.49 4.34,24.62 0.00,25.00"/>
    <edge id="ring_north_west" from="r_north" to="r_west" priority="3" numLanes="2" speed="11.11"
          shape="0.00,25.00 -4.34,24.62 -8.55,23.49 -12.50,21.65 -16.07,19.15 -19.15,16.07 -21.65,12.50 -23.49,8.55 -24.62,4.34 -25.00,0.00"/>
    <edge id="ring_west_south" from="r_west" to="r_south" priority="3" numLanes="2" speed="11.11"
          shape="-25.00,0.00 -24.62,-4.34 -23.49,-8.55 -21.65,-12.50 -19.15,-16.07 -16.07,-19.15 -12.50,-21.65 -8.55,-23.49 -4.34,-24.62 0.00,-25.00"/>

    <edge id="east_in"   from="east"    to="r_east"  priority="1" numLanes="1" speed="16.67"/>
    <edge id="east_out"  from="r_east"  to="east"    priority="1" numLanes="1" speed="16.67"/>
    <edge id="north_in"  from="north"   to="r_north" priority="1" numLanes="1" speed="16.67"/>
    <edge id="north_out" from="r_north" to="north"   priority="1" numLanes="1" speed="16.67"/>
    <edge id="west_in"   from="west"    to="r_west"  priority="1" numLanes="1" speed="16.67"/>
    <edge id="west_out"  from="r_west"  to="west"    priority="1" numLanes="1" speed="16.67"/>
    <edge id="south_in"  from="south"   to="r_south" priority="1" numLanes="1" speed="16.67"/>
    <edge id="south_out" from="r_south" to="south"   priority="1" numLanes="1" speed="16.67"/>

    <roundabout nodes="r_south r_east r_north r_west"
                edges="ring_south_east ring_east_north ring_north_west ring_west_south"/>
</edges>
