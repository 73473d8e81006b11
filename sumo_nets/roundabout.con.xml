<?xml version="1.0" encoding="UTF-8"?>
<!-- Every connection of the ring junctions, with its internal lane's shape. Each single-lane
     entry feeds both ring lanes, so that vehicles (and the ego) use the inner lane too and must
     change lanes to leave: exits are reached from the outer lane only. Inside a junction no
     vehicle changes from the inner to the outer lane (changeRight="authority" on the inner
     through lanes: only vClass authority may): a vehicle doing so turns into a foe of an
     entering vehicle that has already committed to the outer lane, which then brakes at
     9 m/s2. That change is made on the ring edges; outer-to-inner is free everywhere.
     The ring's through lanes are exact arcs of radius 24 m (lane 0) and 20 m (lane 1); entries
     and exits are cubic curves tangent to the lanes they join. Each shape starts and ends where
     netconvert cuts the edges (the lane ends in roundabout.net.xml): after moving a node or an
     edge, recompute them. -->
<connections>
    <connection from="ring_west_south" to="ring_south_east" fromLane="0" toLane="0"
                shape="3.78,-23.70 5.05,-23.46 6.30,-23.16 7.53,-22.79 8.74,-22.35 9.93,-21.85 11.09,-21.28 12.22,-20.66 13.31,-19.97 14.36,-19.23 15.37,-18.43 16.34,-17.58"/>
    <connection from="ring_west_south" to="ring_south_east" fromLane="1" toLane="1" changeRight="authority"
                shape="2.05,-19.89 3.12,-19.76 4.18,-19.56 5.22,-19.31 6.26,-19.00 7.27,-18.63 8.26,-18.21 9.23,-17.74 10.17,-17.22 11.08,-16.65 11.96,-16.03 12.81,-15.36 13.62,-14.65 14.39,-13.89"/>
    <connection from="south_in" to="ring_south_east" fromLane="0" toLane="0"
                shape="14.47,-26.02 13.97,-24.92 13.63,-23.93 13.43,-23.03 13.38,-22.20 13.49,-21.43 13.74,-20.68 14.16,-19.94 14.72,-19.19 15.45,-18.41 16.33,-17.57"/>
    <connection from="south_in" to="ring_south_east" fromLane="0" toLane="1"
                shape="14.47,-26.02 13.71,-24.47 13.03,-23.08 12.48,-21.82 12.07,-20.65 11.84,-19.54 11.82,-18.47 12.03,-17.40 12.51,-16.30 13.28,-15.14 14.38,-13.89"/>
    <connection from="ring_west_south" to="south_out" fromLane="0" toLane="0"
                shape="3.78,-23.70 4.99,-23.54 6.05,-23.45 6.99,-23.47 7.83,-23.60 8.58,-23.85 9.25,-24.24 9.87,-24.77 10.46,-25.48 11.03,-26.35 11.59,-27.42"/>
    <connection from="ring_south_east" to="ring_east_north" fromLane="0" toLane="0"
                shape="22.97,-6.95 23.31,-5.72 23.58,-4.46 23.79,-3.20 23.92,-1.92 23.99,-0.64 23.99,0.64 23.92,1.92 23.79,3.20 23.58,4.46 23.31,5.72 22.97,6.95"/>
    <connection from="ring_south_east" to="ring_east_north" fromLane="1" toLane="1" changeRight="authority"
                shape="18.81,-6.80 19.14,-5.79 19.43,-4.76 19.65,-3.72 19.82,-2.66 19.94,-1.60 19.99,-0.53 19.99,0.53 19.94,1.60 19.82,2.66 19.65,3.72 19.43,4.76 19.14,5.79 18.81,6.80"/>
    <connection from="east_in" to="ring_east_north" fromLane="0" toLane="0"
                shape="29.70,1.60 28.50,1.64 27.46,1.76 26.58,1.98 25.82,2.29 25.17,2.73 24.62,3.28 24.14,3.97 23.71,4.81 23.33,5.80 22.96,6.95"/>
    <connection from="east_in" to="ring_east_north" fromLane="0" toLane="1"
                shape="29.70,1.60 27.98,1.59 26.44,1.60 25.07,1.65 23.85,1.80 22.76,2.07 21.79,2.52 20.92,3.17 20.14,4.08 19.44,5.27 18.80,6.80"/>
    <connection from="ring_south_east" to="east_out" fromLane="0" toLane="0"
                shape="22.96,-6.95 23.33,-5.80 23.71,-4.81 24.14,-3.97 24.62,-3.28 25.17,-2.73 25.82,-2.29 26.58,-1.98 27.46,-1.76 28.50,-1.64 29.70,-1.60"/>
    <connection from="ring_east_north" to="ring_north_west" fromLane="0" toLane="0"
                shape="16.34,17.58 15.37,18.43 14.36,19.23 13.31,19.97 12.22,20.66 11.09,21.28 9.93,21.85 8.74,22.35 7.53,22.79 6.30,23.16 5.05,23.46 3.78,23.70"/>
    <connection from="ring_east_north" to="ring_north_west" fromLane="1" toLane="1" changeRight="authority"
                shape="14.39,13.89 13.62,14.65 12.81,15.36 11.96,16.03 11.08,16.65 10.17,17.22 9.23,17.74 8.26,18.21 7.27,18.63 6.26,19.00 5.22,19.31 4.18,19.56 3.12,19.76 2.05,19.89"/>
    <connection from="north_in" to="ring_north_west" fromLane="0" toLane="0"
                shape="11.59,27.42 11.03,26.35 10.46,25.48 9.87,24.77 9.25,24.24 8.58,23.85 7.83,23.60 6.99,23.47 6.05,23.45 4.99,23.54 3.78,23.70"/>
    <connection from="north_in" to="ring_north_west" fromLane="0" toLane="1"
                shape="11.59,27.42 10.84,25.86 10.15,24.47 9.49,23.24 8.82,22.19 8.08,21.32 7.25,20.64 6.27,20.15 5.10,19.86 3.71,19.77 2.05,19.89"/>
    <connection from="ring_east_north" to="north_out" fromLane="0" toLane="0"
                shape="16.33,17.57 15.45,18.41 14.72,19.19 14.16,19.94 13.74,20.68 13.49,21.43 13.38,22.20 13.43,23.03 13.63,23.93 13.97,24.92 14.47,26.02"/>
    <connection from="ring_north_west" to="ring_west_south" fromLane="0" toLane="0"
                shape="-22.97,6.94 -23.31,5.71 -23.58,4.46 -23.79,3.19 -23.92,1.92 -23.99,0.64 -23.99,-0.64 -23.92,-1.92 -23.79,-3.19 -23.58,-4.46 -23.31,-5.71 -22.97,-6.94"/>
    <connection from="ring_north_west" to="ring_west_south" fromLane="1" toLane="1" changeRight="authority"
                shape="-18.81,6.80 -19.14,5.79 -19.43,4.76 -19.65,3.72 -19.82,2.66 -19.94,1.60 -19.99,0.53 -19.99,-0.53 -19.94,-1.60 -19.82,-2.66 -19.65,-3.72 -19.43,-4.76 -19.14,-5.79 -18.81,-6.80"/>
    <connection from="west_in" to="ring_west_south" fromLane="0" toLane="0"
                shape="-29.69,-1.60 -28.49,-1.64 -27.46,-1.76 -26.57,-1.97 -25.81,-2.29 -25.17,-2.72 -24.61,-3.28 -24.13,-3.97 -23.71,-4.80 -23.33,-5.79 -22.96,-6.94"/>
    <connection from="west_in" to="ring_west_south" fromLane="0" toLane="1"
                shape="-29.69,-1.60 -27.97,-1.59 -26.43,-1.59 -25.06,-1.65 -23.83,-1.79 -22.74,-2.07 -21.77,-2.51 -20.90,-3.17 -20.13,-4.08 -19.43,-5.27 -18.80,-6.80"/>
    <connection from="ring_north_west" to="west_out" fromLane="0" toLane="0"
                shape="-22.96,6.94 -23.33,5.79 -23.71,4.80 -24.13,3.97 -24.61,3.28 -25.17,2.72 -25.81,2.29 -26.57,1.97 -27.46,1.76 -28.49,1.64 -29.69,1.60"/>
</connections>
