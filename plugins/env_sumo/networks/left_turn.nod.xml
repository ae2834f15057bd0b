<?xml version="1.0" encoding="UTF-8"?>
<!-- Unprotected left turn: a priority junction C where a two-lane minor road from the south
     meets a two-lane-each-way east-west main road. Coordinates in metres; netconvert is run
     with offset.disable-normalization so they stay as written here. -->
<nodes>
    <node id="C" x="0.0" y="0.0" type="priority"/>
    <node id="W" x="-76.0" y="0.0" type="priority"/>
    <node id="E" x="65.0" y="0.0" type="priority"/>
    <node id="S" x="0.0" y="-64.0" type="priority"/>
</nodes>
