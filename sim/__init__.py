"""The simulated world: a highway-env parking lot with pedestrians and cyclists, a synthetic
radar producing ``saferad.PointCloud``s, the ``saferad/ParkingVRU-v0`` gymnasium environment
and RadarScenes-format recordings. (Not yet built: see the sim issue.)
"""
