<?xml version="1.0" encoding="UTF-8"?>
<!-- The controlled vehicle of both scenarios: accel 5, decel 7.5, emergency decel 9 m/s2, no
     driver imperfection, no speed deviation; it reaches the target speeds about as fast as
     highway-env's ego (8 to 16 m/s in about 1.8 s, 9 m/s to a stop in about 5.4 m). -->
<additional>
    <vType id="ego" vClass="passenger" length="5" width="1.8" accel="5" decel="7.5" emergencyDecel="9"
           sigma="0" speedDev="0" color="220,30,30"/>
</additional>
