//! `spindle-fmi`: the FMI 2.0 file format and C ABI, knowing nothing of the physics.
