# Gives the roundabout's internal junctions the reference network's right of way (run after
# netconvert: cmake -DNET=<roundabout.net.xml> -P reference_junctions.cmake).
#
# A vehicle leaving the ring from the inner lane crosses the outer lane; it waits at an internal
# junction inside the exit turn. The reference's network (built by netedit 1.7) has it wait for
# the outer lane's through traffic only. SUMO 1.15's netconvert also makes it wait for the outer
# lane's own exiting traffic (a second foe lane at that internal junction), and with the
# reference's population the ring then flows at 5.5 m/s instead of the reference's 6.9 (50 test
# flows each, traffic alone): inner-lane exits stall the ring. Keeping only the through lane, the
# last of the two, restores the reference's 6.9 m/s. tests/plugins/env_sumo checks that every
# such junction is left with exactly one foe and that it is a ring through lane.
file(READ "${NET}" text)
string(REGEX REPLACE
  "(<junction id=\":R[ENWS]_[0-9]+_0\" type=\"internal\"[^>]*intLanes=\")[^\" ]+ ([^\" ]+)\""
  "\\1\\2\"" patched "${text}")
if(patched STREQUAL text)
  message(FATAL_ERROR "reference_junctions: no internal junction of the roundabout changed in ${NET}")
endif()
file(WRITE "${NET}" "${patched}")
