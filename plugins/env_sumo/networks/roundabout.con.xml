<?xml version="1.0" encoding="UTF-8"?>
<!-- At every ring node, as in the reference's network: both ring lanes continue, both may exit
     (the inner lane's exit crosses the outer lane and yields to it), and the arm enters either
     ring lane. No U-turns. -->
<connections>
    <connection from="RS_RE" to="RE_RN" fromLane="0" toLane="0"/>
    <connection from="RS_RE" to="RE_RN" fromLane="1" toLane="1"/>
    <connection from="RS_RE" to="E_out" fromLane="0" toLane="0"/>
    <connection from="RS_RE" to="E_out" fromLane="1" toLane="0"/>
    <connection from="E_in" to="RE_RN" fromLane="0" toLane="0"/>
    <connection from="E_in" to="RE_RN" fromLane="0" toLane="1"/>
    <connection from="RE_RN" to="RN_RW" fromLane="0" toLane="0"/>
    <connection from="RE_RN" to="RN_RW" fromLane="1" toLane="1"/>
    <connection from="RE_RN" to="N_out" fromLane="0" toLane="0"/>
    <connection from="RE_RN" to="N_out" fromLane="1" toLane="0"/>
    <connection from="N_in" to="RN_RW" fromLane="0" toLane="0"/>
    <connection from="N_in" to="RN_RW" fromLane="0" toLane="1"/>
    <connection from="RN_RW" to="RW_RS" fromLane="0" toLane="0"/>
    <connection from="RN_RW" to="RW_RS" fromLane="1" toLane="1"/>
    <connection from="RN_RW" to="W_out" fromLane="0" toLane="0"/>
    <connection from="RN_RW" to="W_out" fromLane="1" toLane="0"/>
    <connection from="W_in" to="RW_RS" fromLane="0" toLane="0"/>
    <connection from="W_in" to="RW_RS" fromLane="0" toLane="1"/>
    <connection from="RW_RS" to="RS_RE" fromLane="0" toLane="0"/>
    <connection from="RW_RS" to="RS_RE" fromLane="1" toLane="1"/>
    <connection from="RW_RS" to="S_out" fromLane="0" toLane="0"/>
    <connection from="RW_RS" to="S_out" fromLane="1" toLane="0"/>
    <connection from="S_in" to="RS_RE" fromLane="0" toLane="0"/>
    <connection from="S_in" to="RS_RE" fromLane="0" toLane="1"/>
</connections>
