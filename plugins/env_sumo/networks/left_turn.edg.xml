<?xml version="1.0" encoding="UTF-8"?>
<!-- Main road (priority 3): WC/CE eastbound, EC/CW westbound, 2 lanes each, 3.2 m, 13.89 m/s.
     Minor road (priority 1): SC northbound only, lane 0 right-only, lane 1 left-only. -->
<edges>
    <edge id="WC" from="W" to="C" priority="3" numLanes="2" speed="13.89" width="3.2"/>
    <edge id="CE" from="C" to="E" priority="3" numLanes="2" speed="13.89" width="3.2"/>
    <edge id="EC" from="E" to="C" priority="3" numLanes="2" speed="13.89" width="3.2"/>
    <edge id="CW" from="C" to="W" priority="3" numLanes="2" speed="13.89" width="3.2"/>
    <edge id="SC" from="S" to="C" priority="1" numLanes="2" speed="13.89" width="3.2"/>
</edges>
