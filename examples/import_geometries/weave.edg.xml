<?xml version="1.0" encoding="UTF-8"?>
<edges>
  <edge id="w1" from="p0" to="p1" numLanes="2" speed="33.33" priority="3"/>
  <edge id="w2" from="p1" to="p2" numLanes="2" speed="33.33" priority="3"/>
  <edge id="w3" from="p2" to="p3" numLanes="2" speed="33.33" priority="3"/>
  <edge id="w4" from="p3" to="p4" numLanes="2" speed="33.33" priority="3"/>
  <edge id="w5" from="p4" to="p5" numLanes="2" speed="33.33" priority="3"/>
  <edge id="ona" from="ra" to="p1" numLanes="1" speed="22" priority="1"/>
  <edge id="offb" from="p2" to="xb" numLanes="1" speed="22" priority="1"/>
  <edge id="onc" from="rc" to="p3" numLanes="1" speed="22" priority="1"/>
  <edge id="offd" from="p4" to="xd" numLanes="1" speed="22" priority="1"/>
</edges>
