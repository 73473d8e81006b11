<?xml version="1.0" encoding="UTF-8"?>
<!-- Two-lane roundabout, centre at the origin, with one junction per arm on the ring's
     centre-of-road circle (radius 22 m): r_east at 0 degrees, r_west at 180 degrees, and r_south
     and r_north at -64 and +64 degrees, 26 degrees east of their axes. That puts 128 degrees of
     ring between the south entry and the north exit, so that the ego's path from 20 m before the
     south yield line to 10 m along north_out is 84 m (highway-env's roundabout: about 85 m) with
     compact junctions. The four arms end 200 m from the centre (see roundabout.edg.xml). -->
<nodes>
    <node id="r_south" x="9.64" y="-19.77" type="priority"/>
    <node id="south" x="0.00" y="-200.00" type="dead_end"/>
    <node id="r_east" x="22.00" y="0.00" type="priority"/>
    <node id="east" x="200.00" y="0.00" type="dead_end"/>
    <node id="r_north" x="9.64" y="19.77" type="priority"/>
    <node id="north" x="0.00" y="200.00" type="dead_end"/>
    <node id="r_west" x="-22.00" y="0.00" type="priority"/>
    <node id="west" x="-200.00" y="0.00" type="dead_end"/>
</nodes>
