<?xml version="1.0" encoding="UTF-8"?>
<!-- Unprotected left turn, the reference's geometry (FACTS "Reference network geometry"): a
     priority junction C where a two-lane one-way minor road from the south meets a two-lane-each-way
     east-west main road; no southbound exit. Nodes are placed so that netconvert's edge lengths
     are the reference's to the centimetre: CE/EC 50.00 m, CW/WC 65.00 m, SC 54.23 m; the junction
     spans x -4.0 .. 10.4 as the reference's does. Coordinates in metres (offset normalisation off). -->
<nodes>
    <node id="C" x="0.0" y="0.0" type="priority"/>
    <node id="W" x="-69.00" y="0.0" type="priority"/>
    <node id="E" x="60.40" y="0.0" type="priority"/>
    <node id="S" x="0.0" y="-64.63" type="priority"/>
</nodes>
