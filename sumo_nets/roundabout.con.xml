<?xml version="1.0" encoding="UTF-8"?>
<!-- Each single-lane entry feeds both ring lanes, so that vehicles (and the ego) use the inner
     lane too and must change lanes to leave: exits are reached from the outer lane only. -->
<connections>
    <connection from="south_in" to="ring_south_east" fromLane="0" toLane="0"/>
    <connection from="south_in" to="ring_south_east" fromLane="0" toLane="1"/>
    <connection from="east_in"  to="ring_east_north" fromLane="0" toLane="0"/>
    <connection from="east_in"  to="ring_east_north" fromLane="0" toLane="1"/>
    <connection from="north_in" to="ring_north_west" fromLane="0" toLane="0"/>
    <connection from="north_in" to="ring_north_west" fromLane="0" toLane="1"/>
    <connection from="west_in"  to="ring_west_south" fromLane="0" toLane="0"/>
    <connection from="west_in"  to="ring_west_south" fromLane="0" toLane="1"/>
</connections>
