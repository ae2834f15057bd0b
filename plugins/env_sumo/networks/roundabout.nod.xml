<?xml version="1.0" encoding="UTF-8"?>
<!-- Roundabout: ring nodes R* on a circle of radius 47 m around (0,0), arm ends O* 60 m
     further out: R* = 47 (cos a, sin a), O* = 107 (cos a, sin a) for a = 0, 90, 180, 270 degrees. -->
<nodes>
    <node id="RE" x="47.00" y="0.00" type="priority"/>
    <node id="RN" x="0.00" y="47.00" type="priority"/>
    <node id="RW" x="-47.00" y="0.00" type="priority"/>
    <node id="RS" x="-0.00" y="-47.00" type="priority"/>
    <node id="OE" x="107.00" y="0.00" type="priority"/>
    <node id="ON" x="0.00" y="107.00" type="priority"/>
    <node id="OW" x="-107.00" y="0.00" type="priority"/>
    <node id="OS" x="-0.00" y="-107.00" type="priority"/>
</nodes>
