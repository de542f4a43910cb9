//! The LR B-spline surface program and the layers drawn against the surface; for now the
//! points layer ([`points`]): the survey's points coloured by their distance to it.

pub mod points;
