<?xml version="1.0" encoding="UTF-8"?>
<!-- The roundabout's traffic (the ego's vType is in ego.add.xml).
     traffic   : the distribution every flow draws from; cosim rewrites its probabilities from
                 the scenario's traffic.anomalous_share (the committed value is 0).
     car       : an ordinary SUMO driver (Krauss, driver imperfection sigma 0.5) who wants
                 speedFactor normc(0.83, 0.1, 0.6, 1.0) times the speed limit: it drives at
                 about 13 m/s on the roundabout's 16.67 m/s arms. It plans its lane changes three
                 times as far ahead as SUMO's default (lcStrategic 3): on the roundabout's short
                 ring edges the default sends half the ring traffic onto the inner lane, and
                 vehicles wait there at the ends of edges to change out for their exits.
     anomalous : the same driver, who ignores right of way: at junctions it disregards foes with
                 probability 1 (jmIgnoreFoeProb, any foe slower than jmIgnoreFoeSpeed), accepts
                 no time gap when merging (jmTimegapMinor 0) and is fully impatient. -->
<additional>
    <vType id="car" vClass="passenger" length="5" width="1.8" accel="2.6" decel="4.5" sigma="0.5"
           speedFactor="normc(0.83,0.1,0.6,1.0)" lcStrategic="3" color="200,200,200"/>
    <vType id="anomalous" vClass="passenger" length="5" width="1.8" accel="2.6" decel="4.5"
           sigma="0.5" speedFactor="normc(0.83,0.1,0.6,1.0)" lcStrategic="3" impatience="1"
           jmIgnoreFoeProb="1" jmIgnoreFoeSpeed="50" jmIgnoreJunctionFoeProb="1" jmTimegapMinor="0"
           color="255,140,0"/>
    <vTypeDistribution id="traffic" vTypes="car anomalous" probabilities="1 0"/>
</additional>
