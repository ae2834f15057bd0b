<?xml version="1.0" encoding="UTF-8"?>
<!-- Roundabout, the reference's geometry: ring nodes R* on a circle of radius 47.2 m around (0,0),
     arm ends O* on the same rays, placed so that the single-lane arms are the reference's short
     ones (E 16.33 m, N 11.75 m, W 17.69 m, S 14.05 m) and the ring quarters 65.36 m
     (reference 64.6-66.0 m): 642 m of lane in all, as the reference's. -->
<nodes>
    <node id="RE" x="47.20" y="0.00" type="priority"/>
    <node id="RN" x="0.00" y="47.20" type="priority"/>
    <node id="RW" x="-47.20" y="0.00" type="priority"/>
    <node id="RS" x="-0.00" y="-47.20" type="priority"/>
    <node id="OE" x="73.62" y="0.00" type="priority"/>
    <node id="ON" x="0.00" y="69.04" type="priority"/>
    <node id="OW" x="-74.98" y="0.00" type="priority"/>
    <node id="OS" x="-0.00" y="-71.34" type="priority"/>
</nodes>
