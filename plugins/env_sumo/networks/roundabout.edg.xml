<?xml version="1.0" encoding="UTF-8"?>
<!-- Two-lane ring (counter-clockwise, 27.78 m/s, arcs sampled every 5 degrees) and four
     single-lane arms, each an inbound X_in and an outbound X_out edge. -->
<edges>
    <edge id="RE_RN" from="RE" to="RN" priority="3" numLanes="2" speed="27.78" width="3.2" shape="47.00,0.00 46.82,4.10 46.29,8.16 45.40,12.16 44.17,16.07 42.60,19.86 40.70,23.50 38.50,26.96 36.00,30.21 33.23,33.23 30.21,36.00 26.96,38.50 23.50,40.70 19.86,42.60 16.07,44.17 12.16,45.40 8.16,46.29 4.10,46.82 0.00,47.00"/>
    <edge id="RN_RW" from="RN" to="RW" priority="3" numLanes="2" speed="27.78" width="3.2" shape="0.00,47.00 -4.10,46.82 -8.16,46.29 -12.16,45.40 -16.07,44.17 -19.86,42.60 -23.50,40.70 -26.96,38.50 -30.21,36.00 -33.23,33.23 -36.00,30.21 -38.50,26.96 -40.70,23.50 -42.60,19.86 -44.17,16.07 -45.40,12.16 -46.29,8.16 -46.82,4.10 -47.00,0.00"/>
    <edge id="RW_RS" from="RW" to="RS" priority="3" numLanes="2" speed="27.78" width="3.2" shape="-47.00,0.00 -46.82,-4.10 -46.29,-8.16 -45.40,-12.16 -44.17,-16.07 -42.60,-19.86 -40.70,-23.50 -38.50,-26.96 -36.00,-30.21 -33.23,-33.23 -30.21,-36.00 -26.96,-38.50 -23.50,-40.70 -19.86,-42.60 -16.07,-44.17 -12.16,-45.40 -8.16,-46.29 -4.10,-46.82 -0.00,-47.00"/>
    <edge id="RS_RE" from="RS" to="RE" priority="3" numLanes="2" speed="27.78" width="3.2" shape="-0.00,-47.00 4.10,-46.82 8.16,-46.29 12.16,-45.40 16.07,-44.17 19.86,-42.60 23.50,-40.70 26.96,-38.50 30.21,-36.00 33.23,-33.23 36.00,-30.21 38.50,-26.96 40.70,-23.50 42.60,-19.86 44.17,-16.07 45.40,-12.16 46.29,-8.16 46.82,-4.10 47.00,0.00"/>
    <edge id="E_in" from="OE" to="RE" priority="1" numLanes="1" speed="13.89" width="3.2"/>
    <edge id="E_out" from="RE" to="OE" priority="1" numLanes="1" speed="13.89" width="3.2"/>
    <edge id="N_in" from="ON" to="RN" priority="1" numLanes="1" speed="13.89" width="3.2"/>
    <edge id="N_out" from="RN" to="ON" priority="1" numLanes="1" speed="13.89" width="3.2"/>
    <edge id="W_in" from="OW" to="RW" priority="1" numLanes="1" speed="13.89" width="3.2"/>
    <edge id="W_out" from="RW" to="OW" priority="1" numLanes="1" speed="13.89" width="3.2"/>
    <edge id="S_in" from="OS" to="RS" priority="1" numLanes="1" speed="13.89" width="3.2"/>
    <edge id="S_out" from="RS" to="OS" priority="1" numLanes="1" speed="13.89" width="3.2"/>
    <roundabout nodes="RE RN RW RS" edges="RE_RN RN_RW RW_RS RS_RE"/>
</edges>
