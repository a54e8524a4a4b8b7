<?xml version="1.0" encoding="UTF-8"?>
<additional>
  <inductionLoop id="w1_l0" lane="w1_0" pos="300" period="30" file="loops.xml"/>
  <inductionLoop id="w1_l1" lane="w1_1" pos="300" period="30" file="loops.xml"/>
  <inductionLoop id="w3_l0" lane="w3_0" pos="900" period="30" file="loops.xml"/>
  <inductionLoop id="w3_l1" lane="w3_1" pos="900" period="30" file="loops.xml"/>
  <inductionLoop id="w4_l0" lane="w4_0" pos="600" period="30" file="loops.xml"/>
  <inductionLoop id="w4_l1" lane="w4_1" pos="600" period="30" file="loops.xml"/>
  <edgeData id="truth" period="30" file="edgedata.xml" excludeEmpty="false"/>
</additional>
