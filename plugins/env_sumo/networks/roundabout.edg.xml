<?xml version="1.0" encoding="UTF-8"?>
<!-- Two-lane ring (counter-clockwise, 27.78 m/s, arcs sampled every 5 degrees) and four
     single-lane arms, each an inbound X_in and an outbound X_out edge; the east arm (where the
     ego enters) at 13.89 m/s, the others at 27.78 m/s, as in the reference's network. -->
<edges>
    <edge id="RE_RN" from="RE" to="RN" priority="3" numLanes="2" speed="27.78" width="3.2" shape="47.20,0.00 47.02,4.11 46.48,8.20 45.59,12.22 44.35,16.14 42.78,19.95 40.88,23.60 38.66,27.07 36.16,30.34 33.38,33.38 30.34,36.16 27.07,38.66 23.60,40.88 19.95,42.78 16.14,44.35 12.22,45.59 8.20,46.48 4.11,47.02 0.00,47.20"/>
    <edge id="RN_RW" from="RN" to="RW" priority="3" numLanes="2" speed="27.78" width="3.2" shape="0.00,47.20 -4.11,47.02 -8.20,46.48 -12.22,45.59 -16.14,44.35 -19.95,42.78 -23.60,40.88 -27.07,38.66 -30.34,36.16 -33.38,33.38 -36.16,30.34 -38.66,27.07 -40.88,23.60 -42.78,19.95 -44.35,16.14 -45.59,12.22 -46.48,8.20 -47.02,4.11 -47.20,0.00"/>
    <edge id="RW_RS" from="RW" to="RS" priority="3" numLanes="2" speed="27.78" width="3.2" shape="-47.20,0.00 -47.02,-4.11 -46.48,-8.20 -45.59,-12.22 -44.35,-16.14 -42.78,-19.95 -40.88,-23.60 -38.66,-27.07 -36.16,-30.34 -33.38,-33.38 -30.34,-36.16 -27.07,-38.66 -23.60,-40.88 -19.95,-42.78 -16.14,-44.35 -12.22,-45.59 -8.20,-46.48 -4.11,-47.02 -0.00,-47.20"/>
    <edge id="RS_RE" from="RS" to="RE" priority="3" numLanes="2" speed="27.78" width="3.2" shape="-0.00,-47.20 4.11,-47.02 8.20,-46.48 12.22,-45.59 16.14,-44.35 19.95,-42.78 23.60,-40.88 27.07,-38.66 30.34,-36.16 33.38,-33.38 36.16,-30.34 38.66,-27.07 40.88,-23.60 42.78,-19.95 44.35,-16.14 45.59,-12.22 46.48,-8.20 47.02,-4.11 47.20,-0.00"/>
    <edge id="E_in" from="OE" to="RE" priority="1" numLanes="1" speed="13.89" width="3.2"/>
    <edge id="E_out" from="RE" to="OE" priority="1" numLanes="1" speed="13.89" width="3.2"/>
    <edge id="N_in" from="ON" to="RN" priority="1" numLanes="1" speed="27.78" width="3.2"/>
    <edge id="N_out" from="RN" to="ON" priority="1" numLanes="1" speed="27.78" width="3.2"/>
    <edge id="W_in" from="OW" to="RW" priority="1" numLanes="1" speed="27.78" width="3.2"/>
    <edge id="W_out" from="RW" to="OW" priority="1" numLanes="1" speed="27.78" width="3.2"/>
    <edge id="S_in" from="OS" to="RS" priority="1" numLanes="1" speed="27.78" width="3.2"/>
    <edge id="S_out" from="RS" to="OS" priority="1" numLanes="1" speed="27.78" width="3.2"/>
    <roundabout nodes="RE RN RW RS" edges="RE_RN RN_RW RW_RS RS_RE"/>
</edges>
