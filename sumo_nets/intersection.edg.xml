<?xml version="1.0" encoding="UTF-8"?>
<!-- One lane each way, 4 m wide, 10 m/s (36 km/h). Priority 2 on the east-west road, 1 on the
     north-south road: links from the north and south arms yield to the main road. -->
<edges>
    <edge id="east_in"   from="E" to="C" priority="2" numLanes="1" speed="10.00" width="4"/>
    <edge id="east_out"  from="C" to="E" priority="2" numLanes="1" speed="10.00" width="4"/>
    <edge id="west_in"   from="W" to="C" priority="2" numLanes="1" speed="10.00" width="4"/>
    <edge id="west_out"  from="C" to="W" priority="2" numLanes="1" speed="10.00" width="4"/>
    <edge id="north_in"  from="N" to="C" priority="1" numLanes="1" speed="10.00" width="4"/>
    <edge id="north_out" from="C" to="N" priority="1" numLanes="1" speed="10.00" width="4"/>
    <edge id="south_in"  from="S" to="C" priority="1" numLanes="1" speed="10.00" width="4"/>
    <edge id="south_out" from="C" to="S" priority="1" numLanes="1" speed="10.00" width="4"/>
</edges>
