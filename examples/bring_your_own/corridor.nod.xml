<?xml version="1.0" encoding="UTF-8"?>
<!-- A corridor that rampart did not write: a 3-to-2 lane drop, two on-ramps and an off-ramp. -->
<nodes>
  <node id="n0" x="0" y="0"/>
  <node id="n1" x="600" y="0"/>
  <node id="n2" x="1400" y="0"/>
  <node id="n3" x="2000" y="0"/>
  <node id="n4" x="2800" y="0"/>
  <node id="n5" x="3800" y="0"/>
  <node id="r1" x="1100" y="-180"/>
  <node id="x1" x="2250" y="-160"/>
  <node id="r2" x="2550" y="-160"/>
</nodes>
