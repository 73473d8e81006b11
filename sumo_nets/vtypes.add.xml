<?xml version="1.0" encoding="UTF-8"?>
<!-- Vehicle types shared by both networks.
     traffic   : the distribution every flow draws from; cosim rewrites its probabilities from
                 the scenario's traffic.anomalous_share (the committed value is 0).
     car       : an ordinary SUMO driver (Krauss, driver imperfection sigma 0.5).
     anomalous : a driver who ignores right of way: at junctions it disregards foes with
                 probability 1 (jmIgnoreFoeProb, any foe slower than jmIgnoreFoeSpeed), accepts
                 no time gap when merging (jmTimegapMinor 0) and is fully impatient.
     ego       : the controlled vehicle: no driver imperfection, no speed deviation. -->
<additional>
    <vType id="car" vClass="passenger" length="5" width="1.8" accel="2.6" decel="4.5" sigma="0.5"
           speedDev="0.1" color="200,200,200"/>
    <vType id="anomalous" vClass="passenger" length="5" width="1.8" accel="2.6" decel="4.5"
           sigma="0.5" speedDev="0.1" impatience="1" jmIgnoreFoeProb="1" jmIgnoreFoeSpeed="50"
           jmIgnoreJunctionFoeProb="1" jmTimegapMinor="0" color="255,140,0"/>
    <vTypeDistribution id="traffic" vTypes="car anomalous" probabilities="1 0"/>
    <vType id="ego" vClass="passenger" length="5" width="1.8" accel="2.6" decel="4.5" sigma="0"
           speedDev="0" color="220,30,30"/>
</additional>
