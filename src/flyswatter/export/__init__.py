"""Exports for the tools of the field: ROS 2 and a real UR.

* :mod:`~flyswatter.export.moveit` -- MoveIt's joint limits and SRDF, beside the URDF;
* :mod:`~flyswatter.export.rosbag` -- an episode as a ROS 2 bag in MCAP (no ROS needed);
* :mod:`~flyswatter.export.markers` -- the bag's visualization markers: the scene, the
  contact, a sensor-planned fly's sightings;
* :mod:`~flyswatter.export.urdf` -- the UR10 with the swatter as one URDF;
* :mod:`~flyswatter.export.urscript` -- an episode as a URScript program and an RTDE CSV.
"""
