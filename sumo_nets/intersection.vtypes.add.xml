<?xml version="1.0" encoding="UTF-8"?>
<!-- The intersection's traffic (the ego's vType is in ego.add.xml).
     traffic   : the distribution every flow draws from; cosim rewrites its probabilities from
                 the scenario's traffic.anomalous_share (the committed value is 0).
     car       : a SUMO driver (Krauss, driver imperfection sigma 0.5) who wants
                 speedFactor normc(0.83, 0.1, 0.6, 1.0) times the speed limit, 8 +- 1 m/s on the
                 10 m/s arms (the study's traffic), and crosses the main road as boldly as
                 highway-env's drivers do, who yield only to a collision they foresee: no time
                 gap demanded of a foe (jmTimegapMinor 0) and no hesitation at the stop line
                 (jmSigmaMinor 0), impatience 0.7 (foes are asked to brake for it), accel 5 m/s2
                 (highway-env's vehicles reach 6). With SUMO's default gap acceptance the minor
                 arms take no more than 0.02-0.03 veh/s across a main road carrying 0.3, and at
                 the study's 0.15 veh/s an arm their queues grow without end; with these, all four
                 arms carry 0.14-0.15 veh/s (0.56-0.60 in all, measured over an hour). The
                 scenario keeps impatience from growing with waiting time (SUMO option time-to-impatience
                 0): fully impatient drivers force their way in and wreck the junction.
     anomalous : the same driver, who ignores right of way: at junctions it disregards foes with
                 probability 1 (jmIgnoreFoeProb, any foe slower than jmIgnoreFoeSpeed) and is
                 fully impatient. -->
<additional>
    <vType id="car" vClass="passenger" length="5" width="1.8" accel="5" decel="4.5" sigma="0.5"
           speedFactor="normc(0.83,0.1,0.6,1.0)" impatience="0.7" jmTimegapMinor="0" jmSigmaMinor="0"
           color="200,200,200"/>
    <vType id="anomalous" vClass="passenger" length="5" width="1.8" accel="5" decel="4.5" sigma="0.5"
           speedFactor="normc(0.83,0.1,0.6,1.0)" impatience="1" jmIgnoreFoeProb="1" jmIgnoreFoeSpeed="50"
           jmIgnoreJunctionFoeProb="1" jmTimegapMinor="0" jmSigmaMinor="0" color="255,140,0"/>
    <vTypeDistribution id="traffic" vTypes="car anomalous" probabilities="1 0"/>
</additional>
