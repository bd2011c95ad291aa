//! Rigid-body dynamics on jets: URDF model, kinematics, RNEA, acceleration energies (DESIGN.md §2).
