<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-16 06:21:47 by Eclipse SUMO netconvert Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="/work/wt/import/examples/bring_your_own/corridor.nod.xml"/>
        <edge-files value="/work/wt/import/examples/bring_your_own/corridor.edg.xml"/>
    </input>

    <output>
        <output-file value="net.net.xml"/>
    </output>

    <ramp_guessing>
        <ramps.guess value="true"/>
    </ramp_guessing>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</configuration>
-->

<net version="1.9" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,180.00" convBoundary="0.00,0.00,3800.00,180.00" origBoundary="0.00,-180.00,3800.00,0.00" projParameter="!"/>

    <edge id=":m3-AddedOffRampNode_0" function="internal">
        <lane id=":m3-AddedOffRampNode_0_0" index="0" speed="30.00" length="8.27" shape="1896.00,175.20 1898.46,174.70 1900.00,173.60 1901.54,172.50 1904.00,172.00"/>
        <lane id=":m3-AddedOffRampNode_0_1" index="1" speed="30.00" length="8.27" shape="1896.00,175.20 1904.00,175.20"/>
        <lane id=":m3-AddedOffRampNode_0_2" index="2" speed="30.00" length="8.27" shape="1896.00,178.40 1904.00,178.40"/>
    </edge>
    <edge id=":m3-AddedOnRampNode_0" function="internal">
        <lane id=":m3-AddedOnRampNode_0_0" index="0" speed="30.00" length="8.00" shape="1496.00,175.20 1504.00,175.20"/>
        <lane id=":m3-AddedOnRampNode_0_1" index="1" speed="30.00" length="8.00" shape="1496.00,178.40 1504.00,178.40"/>
    </edge>
    <edge id=":m5-AddedOnRampNode_0" function="internal">
        <lane id=":m5-AddedOnRampNode_0_0" index="0" speed="30.00" length="8.00" shape="2896.00,175.20 2904.00,175.20"/>
        <lane id=":m5-AddedOnRampNode_0_1" index="1" speed="30.00" length="8.00" shape="2896.00,178.40 2904.00,178.40"/>
    </edge>
    <edge id=":n1_0" function="internal">
        <lane id=":n1_0_0" index="0" speed="30.00" length="8.00" shape="596.00,175.20 604.00,175.20"/>
        <lane id=":n1_0_1" index="1" speed="30.00" length="8.00" shape="596.00,178.40 604.00,178.40"/>
    </edge>
    <edge id=":n2_0" function="internal">
        <lane id=":n2_0_0" index="0" speed="9.17" length="3.80" shape="1398.76,171.03 1399.74,171.58 1400.47,171.87 1401.24,171.98 1402.36,172.00"/>
    </edge>
    <edge id=":n2_1" function="internal">
        <lane id=":n2_1_0" index="0" speed="30.00" length="3.86" shape="1398.50,175.20 1402.36,175.20"/>
        <lane id=":n2_1_1" index="1" speed="30.00" length="3.86" shape="1398.50,178.40 1402.36,178.40"/>
    </edge>
    <edge id=":n3_0" function="internal">
        <lane id=":n3_0_0" index="0" speed="8.80" length="3.84" shape="1997.60,172.00 1998.73,171.98 1999.51,171.86 2000.24,171.55 2001.21,170.98"/>
    </edge>
    <edge id=":n3_1" function="internal">
        <lane id=":n3_1_0" index="0" speed="30.00" length="3.90" shape="1997.60,175.20 2001.50,175.20"/>
        <lane id=":n3_1_1" index="1" speed="30.00" length="3.90" shape="1997.60,178.40 2001.50,178.40"/>
    </edge>
    <edge id=":n4_0" function="internal">
        <lane id=":n4_0_0" index="0" speed="8.80" length="3.84" shape="2798.79,170.98 2799.76,171.55 2800.49,171.86 2801.27,171.98 2802.40,172.00"/>
    </edge>
    <edge id=":n4_1" function="internal">
        <lane id=":n4_1_0" index="0" speed="30.00" length="3.90" shape="2798.50,175.20 2802.40,175.20"/>
        <lane id=":n4_1_1" index="1" speed="30.00" length="3.90" shape="2798.50,178.40 2802.40,178.40"/>
    </edge>

    <edge id="m1" from="n0" to="n1" priority="3">
        <lane id="m1_0" index="0" speed="30.00" length="596.00" shape="0.00,172.00 596.00,172.00"/>
        <lane id="m1_1" index="1" speed="30.00" length="596.00" shape="0.00,175.20 596.00,175.20"/>
        <lane id="m1_2" index="2" speed="30.00" length="596.00" shape="0.00,178.40 596.00,178.40"/>
    </edge>
    <edge id="m2" from="n1" to="n2" priority="3">
        <lane id="m2_0" index="0" speed="30.00" length="794.50" shape="604.00,175.20 1398.50,175.20"/>
        <lane id="m2_1" index="1" speed="30.00" length="794.50" shape="604.00,178.40 1398.50,178.40"/>
    </edge>
    <edge id="m3" from="m3-AddedOnRampNode" to="m3-AddedOffRampNode" priority="3">
        <lane id="m3_0" index="0" speed="30.00" length="392.00" shape="1504.00,175.20 1896.00,175.20"/>
        <lane id="m3_1" index="1" speed="30.00" length="392.00" shape="1504.00,178.40 1896.00,178.40"/>
    </edge>
    <edge id="m3-AddedOffRampEdge" from="m3-AddedOffRampNode" to="n3" priority="3">
        <lane id="m3-AddedOffRampEdge_0" index="0" speed="30.00" length="93.60" shape="1904.00,172.00 1997.60,172.00"/>
        <lane id="m3-AddedOffRampEdge_1" index="1" speed="30.00" length="93.60" shape="1904.00,175.20 1997.60,175.20"/>
        <lane id="m3-AddedOffRampEdge_2" index="2" speed="30.00" length="93.60" shape="1904.00,178.40 1997.60,178.40"/>
    </edge>
    <edge id="m3-AddedOnRampEdge" from="n2" to="m3-AddedOnRampNode" priority="3">
        <lane id="m3-AddedOnRampEdge_0" index="0" speed="30.00" length="93.64" acceleration="1" shape="1402.36,172.00 1496.00,172.00"/>
        <lane id="m3-AddedOnRampEdge_1" index="1" speed="30.00" length="93.64" shape="1402.36,175.20 1496.00,175.20"/>
        <lane id="m3-AddedOnRampEdge_2" index="2" speed="30.00" length="93.64" shape="1402.36,178.40 1496.00,178.40"/>
    </edge>
    <edge id="m4" from="n3" to="n4" priority="3">
        <lane id="m4_0" index="0" speed="30.00" length="797.00" shape="2001.50,175.20 2798.50,175.20"/>
        <lane id="m4_1" index="1" speed="30.00" length="797.00" shape="2001.50,178.40 2798.50,178.40"/>
    </edge>
    <edge id="m5" from="m5-AddedOnRampNode" to="n5" priority="3">
        <lane id="m5_0" index="0" speed="30.00" length="896.00" shape="2904.00,175.20 3800.00,175.20"/>
        <lane id="m5_1" index="1" speed="30.00" length="896.00" shape="2904.00,178.40 3800.00,178.40"/>
    </edge>
    <edge id="m5-AddedOnRampEdge" from="n4" to="m5-AddedOnRampNode" priority="3">
        <lane id="m5-AddedOnRampEdge_0" index="0" speed="30.00" length="93.60" acceleration="1" shape="2802.40,172.00 2896.00,172.00"/>
        <lane id="m5-AddedOnRampEdge_1" index="1" speed="30.00" length="93.60" shape="2802.40,175.20 2896.00,175.20"/>
        <lane id="m5-AddedOnRampEdge_2" index="2" speed="30.00" length="93.60" shape="2802.40,178.40 2896.00,178.40"/>
    </edge>
    <edge id="off1" from="n3" to="x1" priority="1" shape="2000.00,173.60 2250.00,20.00">
        <lane id="off1_0" index="0" speed="20.00" length="291.01" shape="2001.21,170.98 2249.16,18.64"/>
    </edge>
    <edge id="on1" from="r1" to="n2" priority="1" shape="1100.00,0.00 1400.00,173.60">
        <lane id="on1_0" index="0" speed="20.00" length="344.25" shape="1100.80,-1.38 1398.76,171.03"/>
    </edge>
    <edge id="on2" from="r2" to="n4" priority="1" shape="2550.00,20.00 2800.00,173.60">
        <lane id="on2_0" index="0" speed="20.00" length="291.01" shape="2550.84,18.64 2798.79,170.98"/>
    </edge>

    <junction id="m3-AddedOffRampNode" type="priority" x="1900.00" y="180.00" incLanes="m3_0 m3_1" intLanes=":m3-AddedOffRampNode_0_0 :m3-AddedOffRampNode_0_1 :m3-AddedOffRampNode_0_2" shape="1904.00,180.00 1904.00,170.40 1900.97,171.23 1899.03,172.77 1897.79,173.36 1896.00,173.60 1896.00,180.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="m3-AddedOnRampNode" type="priority" x="1500.00" y="180.00" incLanes="m3-AddedOnRampEdge_0 m3-AddedOnRampEdge_1 m3-AddedOnRampEdge_2" intLanes=":m3-AddedOnRampNode_0_0 :m3-AddedOnRampNode_0_1" shape="1504.00,180.00 1504.00,173.60 1500.97,172.77 1499.03,171.23 1497.79,170.64 1496.00,170.40 1496.00,180.00">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="m5-AddedOnRampNode" type="priority" x="2900.00" y="180.00" incLanes="m5-AddedOnRampEdge_0 m5-AddedOnRampEdge_1 m5-AddedOnRampEdge_2" intLanes=":m5-AddedOnRampNode_0_0 :m5-AddedOnRampNode_0_1" shape="2904.00,180.00 2904.00,173.60 2900.97,172.77 2899.03,171.23 2897.79,170.64 2896.00,170.40 2896.00,180.00">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="n0" type="dead_end" x="0.00" y="180.00" incLanes="" intLanes="" shape="0.00,180.00 0.00,170.40"/>
    <junction id="n1" type="priority" x="600.00" y="180.00" incLanes="m1_0 m1_1 m1_2" intLanes=":n1_0_0 :n1_0_1" shape="604.00,180.00 604.00,173.60 600.97,172.77 599.03,171.23 597.79,170.64 596.00,170.40 596.00,180.00">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="n2" type="priority" x="1400.00" y="180.00" incLanes="on1_0 m2_0 m2_1" intLanes=":n2_0_0 :n2_1_0 :n2_1_1" shape="1402.36,180.00 1402.36,170.40 1401.27,170.37 1400.89,170.30 1400.52,170.17 1400.10,169.96 1399.56,169.65 1397.96,172.42 1398.93,173.07 1399.11,173.30 1399.11,173.47 1398.90,173.57 1398.50,173.60 1398.50,180.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="n3" type="priority" x="2000.00" y="180.00" incLanes="m3-AddedOffRampEdge_0 m3-AddedOffRampEdge_1 m3-AddedOffRampEdge_2" intLanes=":n3_0_0 :n3_1_0 :n3_1_1" shape="2001.50,180.00 2001.50,173.60 2000.89,173.46 2000.89,173.29 2001.08,173.04 2001.46,172.73 2002.05,172.34 2000.37,169.61 1999.43,170.15 1999.06,170.29 1998.68,170.36 1998.22,170.39 1997.60,170.40 1997.60,180.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="n4" type="priority" x="2800.00" y="180.00" incLanes="on2_0 m4_0 m4_1" intLanes=":n4_0_0 :n4_1_0 :n4_1_1" shape="2802.40,180.00 2802.40,170.40 2801.32,170.36 2800.94,170.29 2800.57,170.15 2800.16,169.94 2799.63,169.61 2797.95,172.34 2798.92,173.04 2799.11,173.29 2799.11,173.46 2798.90,173.57 2798.50,173.60 2798.50,180.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="n5" type="dead_end" x="3800.00" y="180.00" incLanes="m5_0 m5_1" intLanes="" shape="3800.00,173.60 3800.00,180.00"/>
    <junction id="r1" type="dead_end" x="1100.00" y="0.00" incLanes="" intLanes="" shape="1100.00,0.00 1101.60,-2.77"/>
    <junction id="r2" type="dead_end" x="2550.00" y="20.00" incLanes="" intLanes="" shape="2550.00,20.00 2551.68,17.27"/>
    <junction id="x1" type="dead_end" x="2250.00" y="20.00" incLanes="off1_0" intLanes="" shape="2248.32,17.27 2250.00,20.00"/>

    <connection from="m1" to="m2" fromLane="1" toLane="0" via=":n1_0_0" dir="s" state="M"/>
    <connection from="m1" to="m2" fromLane="2" toLane="1" via=":n1_0_1" dir="s" state="M"/>
    <connection from="m2" to="m3-AddedOnRampEdge" fromLane="0" toLane="1" via=":n2_1_0" dir="s" state="M"/>
    <connection from="m2" to="m3-AddedOnRampEdge" fromLane="1" toLane="2" via=":n2_1_1" dir="s" state="M"/>
    <connection from="m3" to="m3-AddedOffRampEdge" fromLane="0" toLane="0" via=":m3-AddedOffRampNode_0_0" dir="s" state="M"/>
    <connection from="m3" to="m3-AddedOffRampEdge" fromLane="0" toLane="1" via=":m3-AddedOffRampNode_0_1" dir="s" state="M"/>
    <connection from="m3" to="m3-AddedOffRampEdge" fromLane="1" toLane="2" via=":m3-AddedOffRampNode_0_2" dir="s" state="M"/>
    <connection from="m3-AddedOffRampEdge" to="off1" fromLane="0" toLane="0" via=":n3_0_0" dir="R" state="M"/>
    <connection from="m3-AddedOffRampEdge" to="m4" fromLane="1" toLane="0" via=":n3_1_0" dir="s" state="M"/>
    <connection from="m3-AddedOffRampEdge" to="m4" fromLane="2" toLane="1" via=":n3_1_1" dir="s" state="M"/>
    <connection from="m3-AddedOnRampEdge" to="m3" fromLane="1" toLane="0" via=":m3-AddedOnRampNode_0_0" dir="s" state="M"/>
    <connection from="m3-AddedOnRampEdge" to="m3" fromLane="2" toLane="1" via=":m3-AddedOnRampNode_0_1" dir="s" state="M"/>
    <connection from="m4" to="m5-AddedOnRampEdge" fromLane="0" toLane="1" via=":n4_1_0" dir="s" state="M"/>
    <connection from="m4" to="m5-AddedOnRampEdge" fromLane="1" toLane="2" via=":n4_1_1" dir="s" state="M"/>
    <connection from="m5-AddedOnRampEdge" to="m5" fromLane="1" toLane="0" via=":m5-AddedOnRampNode_0_0" dir="s" state="M"/>
    <connection from="m5-AddedOnRampEdge" to="m5" fromLane="2" toLane="1" via=":m5-AddedOnRampNode_0_1" dir="s" state="M"/>
    <connection from="on1" to="m3-AddedOnRampEdge" fromLane="0" toLane="0" via=":n2_0_0" dir="s" state="M"/>
    <connection from="on2" to="m5-AddedOnRampEdge" fromLane="0" toLane="0" via=":n4_0_0" dir="s" state="M"/>

    <connection from=":m3-AddedOffRampNode_0" to="m3-AddedOffRampEdge" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":m3-AddedOffRampNode_0" to="m3-AddedOffRampEdge" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":m3-AddedOffRampNode_0" to="m3-AddedOffRampEdge" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":m3-AddedOnRampNode_0" to="m3" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":m3-AddedOnRampNode_0" to="m3" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":m5-AddedOnRampNode_0" to="m5" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":m5-AddedOnRampNode_0" to="m5" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":n1_0" to="m2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n1_0" to="m2" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":n2_0" to="m3-AddedOnRampEdge" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n2_1" to="m3-AddedOnRampEdge" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":n2_1" to="m3-AddedOnRampEdge" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":n3_0" to="off1" fromLane="0" toLane="0" dir="R" state="M"/>
    <connection from=":n3_1" to="m4" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n3_1" to="m4" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":n4_0" to="m5-AddedOnRampEdge" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n4_1" to="m5-AddedOnRampEdge" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":n4_1" to="m5-AddedOnRampEdge" fromLane="1" toLane="2" dir="s" state="M"/>

</net>
