<robot name="two"><link name="base"><collision><geometry><sphere radius="0.1"/></geometry></collision></link><link name="upper"/><link name="fore"/>
<joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
<joint name="elbow" type="prismatic"><parent link="upper"/><child link="fore"/><origin xyz="0.5 0 0" rpy="0 1 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.2" velocity="2" effort="1"/></joint></robot>
