<?xml version="1.0" encoding="UTF-8"?>
<edges>
  <edge id="m1" from="n0" to="n1" numLanes="3" speed="30" priority="3"/>
  <edge id="m2" from="n1" to="n2" numLanes="2" speed="30" priority="3"/>
  <edge id="m3" from="n2" to="n3" numLanes="2" speed="30" priority="3"/>
  <edge id="m4" from="n3" to="n4" numLanes="2" speed="30" priority="3"/>
  <edge id="m5" from="n4" to="n5" numLanes="2" speed="30" priority="3"/>
  <edge id="on1" from="r1" to="n2" numLanes="1" speed="20" priority="1"/>
  <edge id="off1" from="n3" to="x1" numLanes="1" speed="20" priority="1"/>
  <edge id="on2" from="r2" to="n4" numLanes="1" speed="20" priority="1"/>
</edges>
