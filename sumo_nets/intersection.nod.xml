<?xml version="1.0" encoding="UTF-8"?>
<!-- 4-way priority intersection, junction centre at the origin. The east-west road has
     priority (see intersection.edg.xml); every arm is 200 m long. -->
<nodes>
    <node id="C" x="0" y="0" type="priority"/>
    <node id="N" x="0" y="200" type="dead_end"/>
    <node id="E" x="200" y="0" type="dead_end"/>
    <node id="S" x="0" y="-200" type="dead_end"/>
    <node id="W" x="-200" y="0" type="dead_end"/>
</nodes>
