<?xml version="1.0" encoding="UTF-8"?>

<net version="1.20" junctionCornerDetail="5" junctionLinkDetail="16" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="-200.00,-200.00,200.00,200.00" origBoundary="-200.00,-200.00,200.00,200.00" projParameter="!"/>

    <edge id=":C_0" function="internal">
        <lane id=":C_0_0" index="0" speed="8.18" length="14.60" width="4.00" shape="-2.00,11.00 -2.04,9.84 -2.16,8.76 -2.36,7.76 -2.64,6.84 -3.00,6.00 -3.44,5.24 -3.96,4.56 -4.56,3.96 -5.24,3.44 -6.00,3.00 -6.84,2.64 -7.76,2.36 -8.76,2.16 -9.84,2.04 -11.00,2.00"/>
    </edge>
    <edge id=":C_1" function="internal">
        <lane id=":C_1_0" index="0" speed="10.00" length="22.00" width="4.00" shape="-2.00,11.00 -2.00,-11.00"/>
    </edge>
    <edge id=":C_2" function="internal">
        <lane id=":C_2_0" index="0" speed="9.70" length="21.09" width="4.00" shape="-2.00,11.00 -1.94,9.32 -1.77,7.76 -1.48,6.32 -1.08,4.99 -0.56,3.78 0.08,2.68 0.83,1.70 1.70,0.83 2.68,0.08 3.78,-0.56 4.99,-1.08 6.32,-1.48 7.76,-1.77 9.32,-1.94 11.00,-2.00"/>
    </edge>
    <edge id=":C_3" function="internal">
        <lane id=":C_3_0" index="0" speed="8.18" length="14.60" width="4.00" shape="11.00,2.00 9.84,2.04 8.76,2.16 7.76,2.36 6.84,2.64 6.00,3.00 5.24,3.44 4.56,3.96 3.96,4.56 3.44,5.24 3.00,6.00 2.64,6.84 2.36,7.76 2.16,8.76 2.04,9.84 2.00,11.00"/>
    </edge>
    <edge id=":C_4" function="internal">
        <lane id=":C_4_0" index="0" speed="10.00" length="22.00" width="4.00" shape="11.00,2.00 -11.00,2.00"/>
    </edge>
    <edge id=":C_5" function="internal">
        <lane id=":C_5_0" index="0" speed="9.70" length="6.41" width="4.00" shape="11.00,2.00 9.32,1.94 7.76,1.77 6.32,1.48 4.99,1.08 4.72,0.96"/>
    </edge>
    <edge id=":C_12" function="internal">
        <lane id=":C_12_0" index="0" speed="9.70" length="14.69" width="4.00" shape="4.72,0.96 3.78,0.56 2.68,-0.08 1.70,-0.83 0.83,-1.70 0.08,-2.68 -0.56,-3.78 -1.08,-4.99 -1.48,-6.32 -1.77,-7.76 -1.94,-9.32 -2.00,-11.00"/>
    </edge>
    <edge id=":C_6" function="internal">
        <lane id=":C_6_0" index="0" speed="8.18" length="14.60" width="4.00" shape="2.00,-11.00 2.04,-9.84 2.16,-8.76 2.36,-7.76 2.64,-6.84 3.00,-6.00 3.44,-5.24 3.96,-4.56 4.56,-3.96 5.24,-3.44 6.00,-3.00 6.84,-2.64 7.76,-2.36 8.76,-2.16 9.84,-2.04 11.00,-2.00"/>
    </edge>
    <edge id=":C_7" function="internal">
        <lane id=":C_7_0" index="0" speed="10.00" length="22.00" width="4.00" shape="2.00,-11.00 2.00,11.00"/>
    </edge>
    <edge id=":C_8" function="internal">
        <lane id=":C_8_0" index="0" speed="9.70" length="21.09" width="4.00" shape="2.00,-11.00 1.94,-9.32 1.77,-7.76 1.48,-6.32 1.08,-4.99 0.56,-3.78 -0.08,-2.68 -0.83,-1.70 -1.70,-0.83 -2.68,-0.08 -3.78,0.56 -4.99,1.08 -6.32,1.48 -7.76,1.77 -9.32,1.94 -11.00,2.00"/>
    </edge>
    <edge id=":C_9" function="internal">
        <lane id=":C_9_0" index="0" speed="8.18" length="14.60" width="4.00" shape="-11.00,-2.00 -9.84,-2.04 -8.76,-2.16 -7.76,-2.36 -6.84,-2.64 -6.00,-3.00 -5.24,-3.44 -4.56,-3.96 -3.96,-4.56 -3.44,-5.24 -3.00,-6.00 -2.64,-6.84 -2.36,-7.76 -2.16,-8.76 -2.04,-9.84 -2.00,-11.00"/>
    </edge>
    <edge id=":C_10" function="internal">
        <lane id=":C_10_0" index="0" speed="10.00" length="22.00" width="4.00" shape="-11.00,-2.00 11.00,-2.00"/>
    </edge>
    <edge id=":C_11" function="internal">
        <lane id=":C_11_0" index="0" speed="9.70" length="6.41" width="4.00" shape="-11.00,-2.00 -9.32,-1.94 -7.76,-1.77 -6.32,-1.48 -4.99,-1.08 -4.72,-0.96"/>
    </edge>
    <edge id=":C_13" function="internal">
        <lane id=":C_13_0" index="0" speed="9.70" length="14.69" width="4.00" shape="-4.72,-0.96 -3.78,-0.56 -2.68,0.08 -1.70,0.83 -0.83,1.70 -0.08,2.68 0.56,3.78 1.08,4.99 1.48,6.32 1.77,7.76 1.94,9.32 2.00,11.00"/>
    </edge>

    <edge id="east_in" from="E" to="C" priority="2">
        <lane id="east_in_0" index="0" speed="10.00" length="189.00" width="4.00" shape="200.00,2.00 11.00,2.00"/>
    </edge>
    <edge id="east_out" from="C" to="E" priority="2">
        <lane id="east_out_0" index="0" speed="10.00" length="189.00" width="4.00" shape="11.00,-2.00 200.00,-2.00"/>
    </edge>
    <edge id="north_in" from="N" to="C" priority="1">
        <lane id="north_in_0" index="0" speed="10.00" length="189.00" width="4.00" shape="-2.00,200.00 -2.00,11.00"/>
    </edge>
    <edge id="north_out" from="C" to="N" priority="1">
        <lane id="north_out_0" index="0" speed="10.00" length="189.00" width="4.00" shape="2.00,11.00 2.00,200.00"/>
    </edge>
    <edge id="south_in" from="S" to="C" priority="1">
        <lane id="south_in_0" index="0" speed="10.00" length="189.00" width="4.00" shape="2.00,-200.00 2.00,-11.00"/>
    </edge>
    <edge id="south_out" from="C" to="S" priority="1">
        <lane id="south_out_0" index="0" speed="10.00" length="189.00" width="4.00" shape="-2.00,-11.00 -2.00,-200.00"/>
    </edge>
    <edge id="west_in" from="W" to="C" priority="2">
        <lane id="west_in_0" index="0" speed="10.00" length="189.00" width="4.00" shape="-200.00,-2.00 -11.00,-2.00"/>
    </edge>
    <edge id="west_out" from="C" to="W" priority="2">
        <lane id="west_out_0" index="0" speed="10.00" length="189.00" width="4.00" shape="-11.00,2.00 -200.00,2.00"/>
    </edge>

    <junction id="C" type="priority" x="0.00" y="0.00" incLanes="north_in_0 east_in_0 south_in_0 west_in_0" intLanes=":C_0_0 :C_1_0 :C_2_0 :C_3_0 :C_4_0 :C_12_0 :C_6_0 :C_7_0 :C_8_0 :C_9_0 :C_10_0 :C_13_0" shape="-4.00,11.00 4.00,11.00 4.19,8.86 4.78,7.11 5.75,5.75 7.11,4.78 8.86,4.19 11.00,4.00 11.00,-4.00 8.86,-4.19 7.11,-4.78 5.75,-5.75 4.78,-7.11 4.19,-8.86 4.00,-11.00 -4.00,-11.00 -4.19,-8.86 -4.78,-7.11 -5.75,-5.75 -7.11,-4.78 -8.86,-4.19 -11.00,-4.00 -11.00,4.00 -8.86,4.19 -7.11,4.78 -5.75,5.75 -4.78,7.11 -4.19,8.86" radius="7.00">
        <request index="0"  response="000000010000" foes="000100010000" cont="0"/>
        <request index="1"  response="111000110000" foes="111100110000" cont="0"/>
        <request index="2"  response="110011110000" foes="110011110000" cont="0"/>
        <request index="3"  response="000000000000" foes="100010000000" cont="0"/>
        <request index="4"  response="000000000000" foes="100110000111" cont="0"/>
        <request index="5"  response="011000000000" foes="011110000110" cont="1"/>
        <request index="6"  response="010000000000" foes="010000000100" cont="0"/>
        <request index="7"  response="110000111000" foes="110000111100" cont="0"/>
        <request index="8"  response="110000110011" foes="110000110011" cont="0"/>
        <request index="9"  response="000000000000" foes="000000100010" cont="0"/>
        <request index="10" response="000000000000" foes="000111100110" cont="0"/>
        <request index="11" response="000000011000" foes="000110011110" cont="1"/>
    </junction>
    <junction id="E" type="dead_end" x="200.00" y="0.00" incLanes="east_out_0" intLanes="" shape="200.00,0.00 200.00,-4.00 200.00,0.00"/>
    <junction id="N" type="dead_end" x="0.00" y="200.00" incLanes="north_out_0" intLanes="" shape="0.00,200.00 4.00,200.00 0.00,200.00"/>
    <junction id="S" type="dead_end" x="0.00" y="-200.00" incLanes="south_out_0" intLanes="" shape="0.00,-200.00 -4.00,-200.00 0.00,-200.00"/>
    <junction id="W" type="dead_end" x="-200.00" y="0.00" incLanes="west_out_0" intLanes="" shape="-200.00,0.00 -200.00,4.00 -200.00,0.00"/>

    <junction id=":C_12_0" type="internal" x="4.72" y="0.96" incLanes=":C_5_0 west_in_0" intLanes=":C_1_0 :C_2_0 :C_7_0 :C_8_0 :C_9_0 :C_10_0"/>
    <junction id=":C_13_0" type="internal" x="-4.72" y="-0.96" incLanes=":C_11_0 east_in_0" intLanes=":C_1_0 :C_2_0 :C_3_0 :C_4_0 :C_7_0 :C_8_0"/>

    <connection from="east_in" to="north_out" fromLane="0" toLane="0" via=":C_3_0" dir="r" state="M"/>
    <connection from="east_in" to="west_out" fromLane="0" toLane="0" via=":C_4_0" dir="s" state="M"/>
    <connection from="east_in" to="south_out" fromLane="0" toLane="0" via=":C_5_0" dir="l" state="m"/>
    <connection from="north_in" to="west_out" fromLane="0" toLane="0" via=":C_0_0" dir="r" state="m"/>
    <connection from="north_in" to="south_out" fromLane="0" toLane="0" via=":C_1_0" dir="s" state="m"/>
    <connection from="north_in" to="east_out" fromLane="0" toLane="0" via=":C_2_0" dir="l" state="m"/>
    <connection from="south_in" to="east_out" fromLane="0" toLane="0" via=":C_6_0" dir="r" state="m"/>
    <connection from="south_in" to="north_out" fromLane="0" toLane="0" via=":C_7_0" dir="s" state="m"/>
    <connection from="south_in" to="west_out" fromLane="0" toLane="0" via=":C_8_0" dir="l" state="m"/>
    <connection from="west_in" to="south_out" fromLane="0" toLane="0" via=":C_9_0" dir="r" state="M"/>
    <connection from="west_in" to="east_out" fromLane="0" toLane="0" via=":C_10_0" dir="s" state="M"/>
    <connection from="west_in" to="north_out" fromLane="0" toLane="0" via=":C_11_0" dir="l" state="m"/>

    <connection from=":C_0" to="west_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_1" to="south_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_2" to="east_out" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":C_3" to="north_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_4" to="west_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_5" to="south_out" fromLane="0" toLane="0" via=":C_12_0" dir="l" state="m"/>
    <connection from=":C_12" to="south_out" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":C_6" to="east_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_7" to="north_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_8" to="west_out" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":C_9" to="south_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_10" to="east_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_11" to="north_out" fromLane="0" toLane="0" via=":C_13_0" dir="l" state="m"/>
    <connection from=":C_13" to="north_out" fromLane="0" toLane="0" dir="l" state="M"/>

</net>
