<?xml version="1.0" encoding="UTF-8"?>
<!-- 4-way priority intersection, junction centre at the origin. The east-west road has
     priority (see intersection.edg.xml); every arm is 200 m long. A corner radius of 7 m with
     4 m lanes puts the stop lines 11 m from the centre (the end of south_in is at (2, -11)), as
     in highway-env's intersection, and makes the left turn from south_in to west_out 21 m long. -->
<nodes>
    <node id="C" x="0" y="0" type="priority" radius="7"/>
    <node id="N" x="0" y="200" type="dead_end"/>
    <node id="E" x="200" y="0" type="dead_end"/>
    <node id="S" x="0" y="-200" type="dead_end"/>
    <node id="W" x="-200" y="0" type="dead_end"/>
</nodes>
