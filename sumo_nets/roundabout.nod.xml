<?xml version="1.0" encoding="UTF-8"?>
<!-- Two-lane roundabout, centre at the origin: a ring of radius 25 m with one junction per arm
     (r_east, r_north, r_west, r_south) and four arms reaching 200 m from the centre. -->
<nodes>
    <node id="r_east"  x="25.00"  y="0.00"   type="priority"/>
    <node id="r_north" x="0.00"   y="25.00"  type="priority"/>
    <node id="r_west"  x="-25.00" y="0.00"   type="priority"/>
    <node id="r_south" x="0.00"   y="-25.00" type="priority"/>
    <node id="east"    x="200.00" y="0.00"    type="dead_end"/>
    <node id="north"   x="0.00"   y="200.00"  type="dead_end"/>
    <node id="west"    x="-200.00" y="0.00"   type="dead_end"/>
    <node id="south"   x="0.00"   y="-200.00" type="dead_end"/>
</nodes>
