<?xml version="1.0" encoding="UTF-8"?>
<!-- examples/sumo_lane_drop: the detectors of examples/bring_your_own, every one at 30 s; edge data every 30 s. -->
<additional>
  <inductionLoop id="m1_l0" lane="m1_0" pos="300" period="30" file="loops.xml"/>
  <inductionLoop id="m1_l1" lane="m1_1" pos="300" period="30" file="loops.xml"/>
  <inductionLoop id="m1_l2" lane="m1_2" pos="300" period="30" file="loops.xml"/>
  <inductionLoop id="m2_l0" lane="m2_0" pos="400" period="30" file="loops.xml"/>
  <inductionLoop id="m2_l1" lane="m2_1" pos="400" period="30" file="loops.xml"/>
  <inductionLoop id="m4_l0" lane="m4_0" pos="400" period="30" file="loops.xml"/>
  <inductionLoop id="m4_l1" lane="m4_1" pos="400" period="30" file="loops.xml"/>
  <inductionLoop id="m5_l0" lane="m5_0" pos="500" period="30" file="loops.xml"/>
  <inductionLoop id="m5_l1" lane="m5_1" pos="500" period="30" file="loops.xml"/>
  <inductionLoop id="on1_l0" lane="on1_0" pos="150" period="30" file="loops.xml"/>
  <inductionLoop id="off1_l0" lane="off1_0" pos="100" period="30" file="loops.xml"/>
  <laneAreaDetector id="m3_a0" lane="m3_0" pos="20" length="150" period="30" file="areas.xml"/>
  <laneAreaDetector id="m3_a1" lane="m3_1" pos="20" length="150" period="30" file="areas.xml"/>
  <edgeData id="truth" period="30" file="edgedata.xml" excludeEmpty="false"/>
</additional>
