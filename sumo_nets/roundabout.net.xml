<?xml version="1.0" encoding="UTF-8"?>

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="-200.00,-200.00,200.00,200.00" origBoundary="-200.00,-200.00,200.00,200.00" projParameter="!"/>

    <edge id=":r_east_0" function="internal">
        <lane id=":r_east_0_0" index="0" speed="6.96" length="8.39" shape="34.81,1.60 32.76,1.92 31.11,2.87 29.84,4.45 28.97,6.66"/>
        <lane id=":r_east_0_1" index="1" speed="7.90" length="11.05" shape="34.81,1.60 31.32,1.90 28.64,2.79 26.78,4.29 25.73,6.38"/>
    </edge>
    <edge id=":r_east_2" function="internal">
        <lane id=":r_east_2_0" index="0" speed="6.96" length="8.39" shape="28.97,-6.66 29.84,-4.45 31.11,-2.87 32.76,-1.92 34.81,-1.60"/>
    </edge>
    <edge id=":r_east_3" function="internal">
        <lane id=":r_east_3_0" index="0" speed="11.11" length="13.31" shape="28.97,-6.66 29.94,-2.77 30.26,0.00 29.94,2.77 28.97,6.66"/>
        <lane id=":r_east_3_1" index="1" speed="11.11" length="13.31" shape="25.73,-6.38 26.66,-2.65 26.97,0.00 26.66,2.65 25.73,6.38"/>
    </edge>
    <edge id=":r_north_0" function="internal">
        <lane id=":r_north_0_0" index="0" speed="6.96" length="8.39" shape="-1.60,34.81 -1.92,32.76 -2.87,31.11 -4.45,29.84 -6.66,28.97"/>
        <lane id=":r_north_0_1" index="1" speed="7.90" length="11.05" shape="-1.60,34.81 -1.90,31.32 -2.79,28.64 -4.29,26.78 -6.38,25.73"/>
    </edge>
    <edge id=":r_north_2" function="internal">
        <lane id=":r_north_2_0" index="0" speed="6.96" length="8.39" shape="6.66,28.97 4.45,29.84 2.87,31.11 1.92,32.76 1.60,34.81"/>
    </edge>
    <edge id=":r_north_3" function="internal">
        <lane id=":r_north_3_0" index="0" speed="11.11" length="13.31" shape="6.66,28.97 2.77,29.94 -0.00,30.26 -2.77,29.94 -6.66,28.97"/>
        <lane id=":r_north_3_1" index="1" speed="11.11" length="13.31" shape="6.38,25.73 2.65,26.66 -0.00,26.97 -2.65,26.66 -6.38,25.73"/>
    </edge>
    <edge id=":r_south_0" function="internal">
        <lane id=":r_south_0_0" index="0" speed="6.96" length="8.39" shape="1.60,-34.81 1.92,-32.76 2.87,-31.11 4.45,-29.84 6.66,-28.97"/>
        <lane id=":r_south_0_1" index="1" speed="7.90" length="11.05" shape="1.60,-34.81 1.90,-31.32 2.79,-28.64 4.29,-26.78 6.38,-25.73"/>
    </edge>
    <edge id=":r_south_2" function="internal">
        <lane id=":r_south_2_0" index="0" speed="6.96" length="8.39" shape="-6.66,-28.97 -4.45,-29.84 -2.87,-31.11 -1.92,-32.76 -1.60,-34.81"/>
    </edge>
    <edge id=":r_south_3" function="internal">
        <lane id=":r_south_3_0" index="0" speed="11.11" length="13.31" shape="-6.66,-28.97 -2.77,-29.94 0.00,-30.26 2.77,-29.94 6.66,-28.97"/>
        <lane id=":r_south_3_1" index="1" speed="11.11" length="13.31" shape="-6.38,-25.73 -2.65,-26.66 0.00,-26.97 2.65,-26.66 6.38,-25.73"/>
    </edge>
    <edge id=":r_west_0" function="internal">
        <lane id=":r_west_0_0" index="0" speed="6.96" length="8.39" shape="-28.97,6.66 -29.84,4.45 -31.11,2.87 -32.76,1.92 -34.81,1.60"/>
    </edge>
    <edge id=":r_west_1" function="internal">
        <lane id=":r_west_1_0" index="0" speed="11.11" length="13.31" shape="-28.97,6.66 -29.94,2.77 -30.26,-0.00 -29.94,-2.77 -28.97,-6.66"/>
        <lane id=":r_west_1_1" index="1" speed="11.11" length="13.31" shape="-25.73,6.38 -26.66,2.65 -26.97,-0.00 -26.66,-2.65 -25.73,-6.38"/>
    </edge>
    <edge id=":r_west_3" function="internal">
        <lane id=":r_west_3_0" index="0" speed="6.96" length="8.39" shape="-34.81,-1.60 -32.76,-1.92 -31.11,-2.87 -29.84,-4.45 -28.97,-6.66"/>
        <lane id=":r_west_3_1" index="1" speed="7.90" length="11.05" shape="-34.81,-1.60 -31.32,-1.90 -28.64,-2.79 -26.78,-4.29 -25.73,-6.38"/>
    </edge>

    <edge id="east_in" from="east" to="r_east" priority="1">
        <lane id="east_in_0" index="0" speed="16.67" length="165.19" shape="200.00,1.60 34.81,1.60"/>
    </edge>
    <edge id="east_out" from="r_east" to="east" priority="1">
        <lane id="east_out_0" index="0" speed="16.67" length="165.19" shape="34.81,-1.60 200.00,-1.60"/>
    </edge>
    <edge id="north_in" from="north" to="r_north" priority="1">
        <lane id="north_in_0" index="0" speed="16.67" length="165.19" shape="-1.60,200.00 -1.60,34.81"/>
    </edge>
    <edge id="north_out" from="r_north" to="north" priority="1">
        <lane id="north_out_0" index="0" speed="16.67" length="165.19" shape="1.60,34.81 1.60,200.00"/>
    </edge>
    <edge id="ring_east_north" from="r_east" to="r_north" priority="3" shape="25.00,0.00 24.62,4.34 23.49,8.55 21.65,12.50 19.15,16.07 16.07,19.15 12.50,21.65 8.55,23.49 4.34,24.62 0.00,25.00">
        <lane id="ring_east_north_0" index="0" speed="11.11" length="31.06" shape="28.97,6.66 28.02,10.20 25.82,14.91 22.84,19.17 19.17,22.84 14.91,25.82 10.20,28.02 6.66,28.97"/>
        <lane id="ring_east_north_1" index="1" speed="11.11" length="31.06" shape="25.73,6.38 25.00,9.10 23.04,13.30 20.38,17.10 17.10,20.38 13.30,23.04 9.10,25.00 6.38,25.73"/>
    </edge>
    <edge id="ring_north_west" from="r_north" to="r_west" priority="3" shape="0.00,25.00 -4.34,24.62 -8.55,23.49 -12.50,21.65 -16.07,19.15 -19.15,16.07 -21.65,12.50 -23.49,8.55 -24.62,4.34 -25.00,0.00">
        <lane id="ring_north_west_0" index="0" speed="11.11" length="31.06" shape="-6.66,28.97 -10.20,28.02 -14.91,25.82 -19.17,22.84 -22.84,19.17 -25.82,14.91 -28.02,10.20 -28.97,6.66"/>
        <lane id="ring_north_west_1" index="1" speed="11.11" length="31.06" shape="-6.38,25.73 -9.10,25.00 -13.30,23.04 -17.10,20.38 -20.38,17.10 -23.04,13.30 -25.00,9.10 -25.73,6.38"/>
    </edge>
    <edge id="ring_south_east" from="r_south" to="r_east" priority="3" shape="0.00,-25.00 4.34,-24.62 8.55,-23.49 12.50,-21.65 16.07,-19.15 19.15,-16.07 21.65,-12.50 23.49,-8.55 24.62,-4.34 25.00,0.00">
        <lane id="ring_south_east_0" index="0" speed="11.11" length="31.06" shape="6.66,-28.97 10.20,-28.02 14.91,-25.82 19.17,-22.84 22.84,-19.17 25.82,-14.91 28.02,-10.20 28.97,-6.66"/>
        <lane id="ring_south_east_1" index="1" speed="11.11" length="31.06" shape="6.38,-25.73 9.10,-25.00 13.30,-23.04 17.10,-20.38 20.38,-17.10 23.04,-13.30 25.00,-9.10 25.73,-6.38"/>
    </edge>
    <edge id="ring_west_south" from="r_west" to="r_south" priority="3" shape="-25.00,0.00 -24.62,-4.34 -23.49,-8.55 -21.65,-12.50 -19.15,-16.07 -16.07,-19.15 -12.50,-21.65 -8.55,-23.49 -4.34,-24.62 0.00,-25.00">
        <lane id="ring_west_south_0" index="0" speed="11.11" length="31.06" shape="-28.97,-6.66 -28.02,-10.20 -25.82,-14.91 -22.84,-19.17 -19.17,-22.84 -14.91,-25.82 -10.20,-28.02 -6.66,-28.97"/>
        <lane id="ring_west_south_1" index="1" speed="11.11" length="31.06" shape="-25.73,-6.38 -25.00,-9.10 -23.04,-13.30 -20.38,-17.10 -17.10,-20.38 -13.30,-23.04 -9.10,-25.00 -6.38,-25.73"/>
    </edge>
    <edge id="south_in" from="south" to="r_south" priority="1">
        <lane id="south_in_0" index="0" speed="16.67" length="165.19" shape="1.60,-200.00 1.60,-34.81"/>
    </edge>
    <edge id="south_out" from="r_south" to="south" priority="1">
        <lane id="south_out_0" index="0" speed="16.67" length="165.19" shape="-1.60,-34.81 -1.60,-200.00"/>
    </edge>
    <edge id="west_in" from="west" to="r_west" priority="1">
        <lane id="west_in_0" index="0" speed="16.67" length="165.19" shape="-200.00,-1.60 -34.81,-1.60"/>
    </edge>
    <edge id="west_out" from="r_west" to="west" priority="1">
        <lane id="west_out_0" index="0" speed="16.67" length="165.19" shape="-34.81,1.60 -200.00,1.60"/>
    </edge>

    <junction id="east" type="dead_end" x="200.00" y="0.00" incLanes="east_out_0" intLanes="" shape="200.00,0.00 200.00,-3.20 200.00,0.00"/>
    <junction id="north" type="dead_end" x="0.00" y="200.00" incLanes="north_out_0" intLanes="" shape="0.00,200.00 3.20,200.00 0.00,200.00"/>
    <junction id="r_east" type="priority" x="25.00" y="0.00" incLanes="east_in_0 ring_south_east_0 ring_south_east_1" intLanes=":r_east_0_0 :r_east_0_1 :r_east_2_0 :r_east_3_0 :r_east_3_1" shape="34.81,3.20 34.81,-3.20 32.89,-3.60 32.12,-4.10 31.48,-4.80 30.97,-5.71 30.58,-6.81 24.11,-6.23 24.79,-3.64 25.19,-1.66 25.32,0.00 25.19,1.66 24.79,3.64 24.11,6.23 30.58,6.81 31.48,4.80 32.12,4.10 32.89,3.60 33.79,3.30">
        <request index="0" response="01000" foes="01000" cont="0"/>
        <request index="1" response="11000" foes="11000" cont="0"/>
        <request index="2" response="00000" foes="00000" cont="0"/>
        <request index="3" response="00000" foes="00011" cont="0"/>
        <request index="4" response="00000" foes="00010" cont="0"/>
    </junction>
    <junction id="r_north" type="priority" x="0.00" y="25.00" incLanes="north_in_0 ring_east_north_0 ring_east_north_1" intLanes=":r_north_0_0 :r_north_0_1 :r_north_2_0 :r_north_3_0 :r_north_3_1" shape="-3.20,34.81 3.20,34.81 3.60,32.89 4.10,32.12 4.80,31.48 5.71,30.97 6.81,30.58 6.23,24.11 3.64,24.79 1.66,25.19 -0.00,25.32 -1.66,25.19 -3.64,24.79 -6.23,24.11 -6.81,30.58 -4.80,31.48 -4.10,32.12 -3.60,32.89 -3.30,33.79">
        <request index="0" response="01000" foes="01000" cont="0"/>
        <request index="1" response="11000" foes="11000" cont="0"/>
        <request index="2" response="00000" foes="00000" cont="0"/>
        <request index="3" response="00000" foes="00011" cont="0"/>
        <request index="4" response="00000" foes="00010" cont="0"/>
    </junction>
    <junction id="r_south" type="priority" x="0.00" y="-25.00" incLanes="south_in_0 ring_west_south_0 ring_west_south_1" intLanes=":r_south_0_0 :r_south_0_1 :r_south_2_0 :r_south_3_0 :r_south_3_1" shape="6.23,-24.11 6.81,-30.58 4.80,-31.48 4.10,-32.12 3.60,-32.89 3.30,-33.79 3.20,-34.81 -3.20,-34.81 -3.60,-32.89 -4.10,-32.12 -4.80,-31.48 -5.71,-30.97 -6.81,-30.58 -6.23,-24.11 -3.64,-24.79 -1.66,-25.19 0.00,-25.32 1.66,-25.19 3.64,-24.79">
        <request index="0" response="01000" foes="01000" cont="0"/>
        <request index="1" response="11000" foes="11000" cont="0"/>
        <request index="2" response="00000" foes="00000" cont="0"/>
        <request index="3" response="00000" foes="00011" cont="0"/>
        <request index="4" response="00000" foes="00010" cont="0"/>
    </junction>
    <junction id="r_west" type="priority" x="-25.00" y="0.00" incLanes="ring_north_west_0 ring_north_west_1 west_in_0" intLanes=":r_west_0_0 :r_west_1_0 :r_west_1_1 :r_west_3_0 :r_west_3_1" shape="-30.58,6.81 -24.11,6.23 -24.79,3.64 -25.19,1.66 -25.32,-0.00 -25.19,-1.66 -24.79,-3.64 -24.11,-6.23 -30.58,-6.81 -31.48,-4.80 -32.12,-4.10 -32.89,-3.60 -33.79,-3.30 -34.81,-3.20 -34.81,3.20 -32.89,3.60 -32.12,4.10 -31.48,4.80 -30.97,5.71">
        <request index="0" response="00000" foes="00000" cont="0"/>
        <request index="1" response="00000" foes="11000" cont="0"/>
        <request index="2" response="00000" foes="10000" cont="0"/>
        <request index="3" response="00010" foes="00010" cont="0"/>
        <request index="4" response="00110" foes="00110" cont="0"/>
    </junction>
    <junction id="south" type="dead_end" x="0.00" y="-200.00" incLanes="south_out_0" intLanes="" shape="0.00,-200.00 -3.20,-200.00 0.00,-200.00"/>
    <junction id="west" type="dead_end" x="-200.00" y="0.00" incLanes="west_out_0" intLanes="" shape="-200.00,0.00 -200.00,3.20 -200.00,0.00"/>

    <connection from="east_in" to="ring_east_north" fromLane="0" toLane="0" via=":r_east_0_0" dir="r" state="m" visibility="9.00"/>
    <connection from="east_in" to="ring_east_north" fromLane="0" toLane="1" via=":r_east_0_1" dir="r" state="m" visibility="9.00"/>
    <connection from="north_in" to="ring_north_west" fromLane="0" toLane="0" via=":r_north_0_0" dir="r" state="m" visibility="9.00"/>
    <connection from="north_in" to="ring_north_west" fromLane="0" toLane="1" via=":r_north_0_1" dir="r" state="m" visibility="9.00"/>
    <connection from="ring_east_north" to="north_out" fromLane="0" toLane="0" via=":r_north_2_0" dir="r" state="M"/>
    <connection from="ring_east_north" to="ring_north_west" fromLane="0" toLane="0" via=":r_north_3_0" dir="s" state="M"/>
    <connection from="ring_east_north" to="ring_north_west" fromLane="1" toLane="1" via=":r_north_3_1" dir="s" state="M"/>
    <connection from="ring_north_west" to="west_out" fromLane="0" toLane="0" via=":r_west_0_0" dir="r" state="M"/>
    <connection from="ring_north_west" to="ring_west_south" fromLane="0" toLane="0" via=":r_west_1_0" dir="s" state="M"/>
    <connection from="ring_north_west" to="ring_west_south" fromLane="1" toLane="1" via=":r_west_1_1" dir="s" state="M"/>
    <connection from="ring_south_east" to="east_out" fromLane="0" toLane="0" via=":r_east_2_0" dir="r" state="M"/>
    <connection from="ring_south_east" to="ring_east_north" fromLane="0" toLane="0" via=":r_east_3_0" dir="s" state="M"/>
    <connection from="ring_south_east" to="ring_east_north" fromLane="1" toLane="1" via=":r_east_3_1" dir="s" state="M"/>
    <connection from="ring_west_south" to="south_out" fromLane="0" toLane="0" via=":r_south_2_0" dir="r" state="M"/>
    <connection from="ring_west_south" to="ring_south_east" fromLane="0" toLane="0" via=":r_south_3_0" dir="s" state="M"/>
    <connection from="ring_west_south" to="ring_south_east" fromLane="1" toLane="1" via=":r_south_3_1" dir="s" state="M"/>
    <connection from="south_in" to="ring_south_east" fromLane="0" toLane="0" via=":r_south_0_0" dir="r" state="m" visibility="9.00"/>
    <connection from="south_in" to="ring_south_east" fromLane="0" toLane="1" via=":r_south_0_1" dir="r" state="m" visibility="9.00"/>
    <connection from="west_in" to="ring_west_south" fromLane="0" toLane="0" via=":r_west_3_0" dir="r" state="m" visibility="9.00"/>
    <connection from="west_in" to="ring_west_south" fromLane="0" toLane="1" via=":r_west_3_1" dir="r" state="m" visibility="9.00"/>

    <connection from=":r_east_0" to="ring_east_north" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":r_east_0" to="ring_east_north" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from=":r_east_2" to="east_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":r_east_3" to="ring_east_north" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":r_east_3" to="ring_east_north" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":r_north_0" to="ring_north_west" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":r_north_0" to="ring_north_west" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from=":r_north_2" to="north_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":r_north_3" to="ring_north_west" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":r_north_3" to="ring_north_west" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":r_south_0" to="ring_south_east" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":r_south_0" to="ring_south_east" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from=":r_south_2" to="south_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":r_south_3" to="ring_south_east" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":r_south_3" to="ring_south_east" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":r_west_0" to="west_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":r_west_1" to="ring_west_south" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":r_west_1" to="ring_west_south" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":r_west_3" to="ring_west_south" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":r_west_3" to="ring_west_south" fromLane="1" toLane="1" dir="r" state="M"/>

    <roundabout nodes="r_east r_north r_south r_west" edges="ring_east_north ring_north_west ring_south_east ring_west_south"/>

</net>
