<?xml version="1.0" encoding="UTF-8"?>
<!-- Lane-to-lane connections at C, as the reference's network has them. SC lane 1 turns left into
     either westbound lane (the ego's turn); SC lane 0 only turns right, so for the ego it is a
     dead end (env_sumo ends the episode off_road at its stop line). -->
<connections>
    <connection from="WC" to="CE" fromLane="0" toLane="0"/>
    <connection from="WC" to="CE" fromLane="1" toLane="1"/>
    <connection from="EC" to="CW" fromLane="0" toLane="0"/>
    <connection from="EC" to="CW" fromLane="1" toLane="1"/>
    <connection from="SC" to="CE" fromLane="0" toLane="0"/>
    <connection from="SC" to="CW" fromLane="1" toLane="0"/>
    <connection from="SC" to="CW" fromLane="1" toLane="1"/>
</connections>
