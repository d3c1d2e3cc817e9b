"""How things move, as pure numpy functions of time: the object's paths (`paths`), the belt's speed profiles
(`profiles`), the mobile base's odometry (`odometry`) and the array helpers they share. Frames: the table frame
(m, m/s, rad).

May import: dgrasp's shared modules only.
"""
