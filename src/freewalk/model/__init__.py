"""What does not change while walking (paper 3, 4.1, 4.2): the walk motor (level 1), the
trajectories (level 2) as data, the standard skeleton and its forward kinematics, the mapping of
the trajectories onto the skeleton, personification, and the floors."""
