<?xml version="1.0" encoding="UTF-8"?>
<!-- Ring: two lanes of 4 m, counter-clockwise (right-hand traffic), drawn as 3-degree arcs of
     the 22 m centre-of-road circle (spreadType center): lane centrelines at radius 24 m (outer,
     lane 0) and 20 m (inner, lane 1); its lanes inside the junctions are exact arcs too
     (roundabout.con.xml). SUMO gives both lanes of a ring edge the centre-of-road length: the
     ring edges are 10.5 m long from r_south to r_east to r_north, 30.5 m on the west side.
     Arms: one lane each way (3.2 m) either side of the shape. East and west run straight on
     their axes; south and north run on their axes out to 130 m from the centre, curve in to
     55 m out on their junction's radius and run straight in from there. The end of south_in
     (the yield line) is at (14.47, -26.02), 29.77 m from the centre.
     Speed limit 16.67 m/s (60 km/h) on every edge; netconvert's turn-speed limit leaves the
     ring's junction lanes at 15.6-15.9 m/s (outer) and 13.4-13.7 m/s (inner); traffic
     circulates at 8.5-10 m/s on average. The <roundabout> element gives circulating traffic
     priority over entering traffic at every ring junction. -->
<edges>
    <edge id="ring_south_east" from="r_south" to="r_east" priority="3" numLanes="2" speed="16.67" width="4.00" spreadType="center"
          shape="9.64,-19.77 10.68,-19.23 11.69,-18.64 12.66,-17.99 13.60,-17.29 14.50,-16.54 15.36,-15.75 16.18,-14.91 16.95,-14.03 17.67,-13.11 18.34,-12.15 18.96,-11.16 19.53,-10.13 20.04,-9.08 20.49,-8.00 20.89,-6.90 21.23,-5.78 21.50,-4.65 21.72,-3.50 21.88,-2.34 21.97,-1.17 22.00,0.00"/>
    <edge id="ring_east_north" from="r_east" to="r_north" priority="3" numLanes="2" speed="16.67" width="4.00" spreadType="center"
          shape="22.00,0.00 21.97,1.17 21.88,2.34 21.72,3.50 21.50,4.65 21.23,5.78 20.89,6.90 20.49,8.00 20.04,9.08 19.53,10.13 18.96,11.16 18.34,12.15 17.67,13.11 16.95,14.03 16.18,14.91 15.36,15.75 14.50,16.54 13.60,17.29 12.66,17.99 11.69,18.64 10.68,19.23 9.64,19.77"/>
    <edge id="ring_north_west" from="r_north" to="r_west" priority="3" numLanes="2" speed="16.67" width="4.00" spreadType="center"
          shape="9.64,19.77 8.61,20.25 7.54,20.67 6.46,21.03 5.36,21.34 4.25,21.59 3.12,21.78 1.99,21.91 0.85,21.98 -0.30,22.00 -1.44,21.95 -2.57,21.85 -3.70,21.69 -4.82,21.46 -5.93,21.19 -7.02,20.85 -8.10,20.46 -9.15,20.01 -10.17,19.51 -11.17,18.95 -12.14,18.35 -13.07,17.69 -13.97,16.99 -14.84,16.24 -15.66,15.45 -16.44,14.62 -17.18,13.75 -17.87,12.84 -18.51,11.89 -19.10,10.91 -19.64,9.91 -20.13,8.88 -20.56,7.82 -20.94,6.74 -21.26,5.65 -21.53,4.54 -21.73,3.41 -21.88,2.28 -21.97,1.14 -22.00,0.00"/>
    <edge id="ring_west_south" from="r_west" to="r_south" priority="3" numLanes="2" speed="16.67" width="4.00" spreadType="center"
          shape="-22.00,0.00 -21.97,-1.14 -21.88,-2.28 -21.73,-3.41 -21.53,-4.54 -21.26,-5.65 -20.94,-6.74 -20.56,-7.82 -20.13,-8.88 -19.64,-9.91 -19.10,-10.91 -18.51,-11.89 -17.87,-12.84 -17.18,-13.75 -16.44,-14.62 -15.66,-15.45 -14.84,-16.24 -13.97,-16.99 -13.07,-17.69 -12.14,-18.35 -11.17,-18.95 -10.17,-19.51 -9.15,-20.01 -8.10,-20.46 -7.02,-20.85 -5.93,-21.19 -4.82,-21.46 -3.70,-21.69 -2.57,-21.85 -1.44,-21.95 -0.30,-22.00 0.85,-21.98 1.99,-21.91 3.12,-21.78 4.25,-21.59 5.36,-21.34 6.46,-21.03 7.54,-20.67 8.61,-20.25 9.64,-19.77"/>
    <edge id="south_in" from="south" to="r_south" priority="1" numLanes="1" speed="16.67"
          shape="0.00,-200.00 0.00,-130.00 0.21,-124.95 0.83,-120.30 1.79,-116.02 3.07,-112.06 4.60,-108.39 6.36,-104.99 8.29,-101.81 10.35,-98.82 12.49,-95.99 14.67,-93.29 16.84,-90.68 18.97,-88.12 20.99,-85.59 22.88,-83.04 24.58,-80.45 26.05,-77.77 27.25,-74.99 28.12,-72.05 28.63,-68.94 28.72,-65.60 28.37,-62.02 27.51,-58.15 26.10,-53.97 24.11,-49.43 9.64,-19.77"/>
    <edge id="south_out" from="r_south" to="south" priority="1" numLanes="1" speed="16.67"
          shape="9.64,-19.77 24.11,-49.43 26.10,-53.97 27.51,-58.15 28.37,-62.02 28.72,-65.60 28.63,-68.94 28.12,-72.05 27.25,-74.99 26.05,-77.77 24.58,-80.45 22.88,-83.04 20.99,-85.59 18.97,-88.12 16.84,-90.68 14.67,-93.29 12.49,-95.99 10.35,-98.82 8.29,-101.81 6.36,-104.99 4.60,-108.39 3.07,-112.06 1.79,-116.02 0.83,-120.30 0.21,-124.95 0.00,-130.00 0.00,-200.00"/>
    <edge id="east_in" from="east" to="r_east" priority="1" numLanes="1" speed="16.67"
          shape="200.00,0.00 22.00,0.00"/>
    <edge id="east_out" from="r_east" to="east" priority="1" numLanes="1" speed="16.67"
          shape="22.00,0.00 200.00,0.00"/>
    <edge id="north_in" from="north" to="r_north" priority="1" numLanes="1" speed="16.67"
          shape="0.00,200.00 0.00,130.00 0.21,124.95 0.83,120.30 1.79,116.02 3.07,112.06 4.60,108.39 6.36,104.99 8.29,101.81 10.35,98.82 12.49,95.99 14.67,93.29 16.84,90.68 18.97,88.12 20.99,85.59 22.88,83.04 24.58,80.45 26.05,77.77 27.25,74.99 28.12,72.05 28.63,68.94 28.72,65.60 28.37,62.02 27.51,58.15 26.10,53.97 24.11,49.43 9.64,19.77"/>
    <edge id="north_out" from="r_north" to="north" priority="1" numLanes="1" speed="16.67"
          shape="9.64,19.77 24.11,49.43 26.10,53.97 27.51,58.15 28.37,62.02 28.72,65.60 28.63,68.94 28.12,72.05 27.25,74.99 26.05,77.77 24.58,80.45 22.88,83.04 20.99,85.59 18.97,88.12 16.84,90.68 14.67,93.29 12.49,95.99 10.35,98.82 8.29,101.81 6.36,104.99 4.60,108.39 3.07,112.06 1.79,116.02 0.83,120.30 0.21,124.95 0.00,130.00 0.00,200.00"/>
    <edge id="west_in" from="west" to="r_west" priority="1" numLanes="1" speed="16.67"
          shape="-200.00,0.00 -22.00,0.00"/>
    <edge id="west_out" from="r_west" to="west" priority="1" numLanes="1" speed="16.67"
          shape="-22.00,0.00 -200.00,0.00"/>

    <roundabout nodes="r_south r_east r_north r_west"
                edges="ring_south_east ring_east_north ring_north_west ring_west_south"/>
</edges>
