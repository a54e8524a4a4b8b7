<?xml version="1.0" encoding="UTF-8"?>
<!-- Demand: a mainline peak above the two lanes after the lane drop, ramp traffic, an exit. -->
<routes>
  <vType id="car" accel="2.6" decel="4.5" sigma="0.5" length="5" minGap="2.5" maxSpeed="33"/>
  <flow id="through_a" type="car" from="m1" to="m5" begin="0" end="600" vehsPerHour="2200" departLane="best" departSpeed="max"/>
  <flow id="leaving" type="car" from="m1" to="off1" begin="0" end="1800" vehsPerHour="300" departLane="best" departSpeed="max"/>
  <flow id="ramp1" type="car" from="on1" to="m5" begin="0" end="1800" vehsPerHour="450" departLane="best" departSpeed="max"/>
  <flow id="ramp1_off" type="car" from="on1" to="off1" begin="0" end="1800" vehsPerHour="100" departLane="best" departSpeed="max"/>
  <flow id="ramp2" type="car" from="on2" to="m5" begin="0" end="1800" vehsPerHour="400" departLane="best" departSpeed="max"/>
  <flow id="through_b" type="car" from="m1" to="m5" begin="600" end="1200" vehsPerHour="3500" departLane="best" departSpeed="max"/>
  <flow id="through_c" type="car" from="m1" to="m5" begin="1200" end="1800" vehsPerHour="1800" departLane="best" departSpeed="max"/>
</routes>
