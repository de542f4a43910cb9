//! The LR B-spline surface program.

pub mod samples;
