<?xml version="1.0" encoding="UTF-8"?>
<!-- Demand: a 10-minute mainline peak and a ramp peak at the long on-ramp onc (merge bottleneck). -->
<routes>
  <vType id="car" accel="2.6" decel="4.5" sigma="0.5" length="5" minGap="2.5" maxSpeed="36"/>
  <flow id="t1" type="car" from="w1" to="w5" begin="0" end="1800" vehsPerHour="1900" departLane="best" departSpeed="max"/>
  <flow id="xb" type="car" from="w1" to="offb" begin="0" end="1800" vehsPerHour="250" departLane="best" departSpeed="max"/>
  <flow id="ab" type="car" from="ona" to="offb" begin="0" end="1800" vehsPerHour="80" departLane="best" departSpeed="max"/>
  <flow id="a5" type="car" from="ona" to="w5" begin="0" end="1800" vehsPerHour="300" departLane="best" departSpeed="max"/>
  <flow id="c5" type="car" from="onc" to="w5" begin="0" end="1800" vehsPerHour="450" departLane="best" departSpeed="max"/>
  <flow id="cd" type="car" from="onc" to="offd" begin="0" end="1800" vehsPerHour="150" departLane="best" departSpeed="max"/>
  <flow id="1d" type="car" from="w1" to="offd" begin="0" end="1800" vehsPerHour="350" departLane="best" departSpeed="max"/>
  <flow id="t2" type="car" from="w1" to="w5" begin="500" end="1100" vehsPerHour="1000" departLane="best" departSpeed="max"/>
  <flow id="c5p" type="car" from="onc" to="w5" begin="600" end="1100" vehsPerHour="600" departLane="best" departSpeed="max"/>
</routes>
