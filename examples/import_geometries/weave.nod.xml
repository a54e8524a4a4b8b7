<?xml version="1.0" encoding="UTF-8"?>
<!-- Ramps at uneven spacing: an on-ramp and an off-ramp 400 m apart (a short weave), a long on-ramp, a far exit. -->
<nodes>
  <node id="p0" x="0" y="0"/>
  <node id="p1" x="700" y="0"/>
  <node id="p2" x="1100" y="0"/>
  <node id="p3" x="3000" y="0"/>
  <node id="p4" x="4300" y="0"/>
  <node id="p5" x="5000" y="0"/>
  <node id="ra" x="480" y="-150"/>
  <node id="xb" x="1350" y="-150"/>
  <node id="rc" x="2550" y="-250"/>
  <node id="xd" x="4550" y="-150"/>
</nodes>
