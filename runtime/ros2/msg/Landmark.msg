# pfnav_msgs/msg/Landmark: what pfnav's landmark sensor reports, on /pfnav/landmark. An
# infrared beacon on the ceiling sends its id; the robot hears it with six horizontal receivers
# and one facing up (only the upward one hears a beacon the robot is under).

# The id when no landmark is heard.
uint8 NONE=255
# The sector of the upward receiver.
uint8 SECTOR_ABOVE=6

# When the reading was taken; frame_id is the robot's (base_link).
std_msgs/Header header
# The landmark heard: 0-35 are the map's landmarks 0-9, A-Z; NONE when nothing is heard.
uint8 id
# The receiver that heard it: 0-5 are the horizontal ones, receiver k facing k x 60 degrees
# clockwise from the front (seen from above; 1 is 60 degrees to the right, -60 degrees in
# REP 103's counter-clockwise angles) and covering 30 degrees either side; SECTOR_ABOVE is the
# upward one. Ignored when id is NONE.
uint8 sector
# True when the robot is in the landmark's near zone (under it).
bool near
