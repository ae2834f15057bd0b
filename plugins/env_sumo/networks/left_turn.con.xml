<?xml version="1.0" encoding="UTF-8"?>
<!-- Lane-to-lane connections at C, spelled out so netconvert guesses nothing. The ego's left
     turn is SC lane 1 -> CW lane 0 (the rightmost westbound lane). -->
<connections>
    <connection from="WC" to="CE" fromLane="0" toLane="0"/>
    <connection from="WC" to="CE" fromLane="1" toLane="1"/>
    <connection from="EC" to="CW" fromLane="0" toLane="0"/>
    <connection from="EC" to="CW" fromLane="1" toLane="1"/>
    <connection from="SC" to="CE" fromLane="0" toLane="0"/>
    <connection from="SC" to="CW" fromLane="1" toLane="0"/>
    <connection from="WC" to="CS" fromLane="0" toLane="0"/>
    <connection from="EC" to="CS" fromLane="1" toLane="1"/>
</connections>
