//! Other programs' model formats written from a validated robot: today
//! MuJoCo's MJCF ([`mjcf`]). An export reads only `pardyn::model` and the
//! inverse geometric model (to place the legs at the pose it is written
//! at); it computes no dynamics and knows no table format.

pub mod mjcf;
