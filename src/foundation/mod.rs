//! The lumped Kao-Winkler foundation (physics.md, law 1): the substrate's surface as a row of
//! nodes, each a nonlinear spring p = K w^m, with an optional shear layer coupling them.
//!
//! - [`law`]: the Kao law of one node, regularised near zero deflection;
//! - [`calibration`]: K and m from the material, so that a rigid cylinder of R_ref on the bare
//!   bed reproduces eq. 13 (with or without the shear layer);
//! - [`nodes`]: the row of nodes and which body presses each;
//! - [`shear_layer`]: the Pasternak layer and its solve.

pub mod calibration;
pub mod law;
pub mod nodes;
pub mod shear_layer;

pub use calibration::{
    beta, calibrate_circle, calibrate_parabolic, calibrate_shear, circle_force, ln_gamma,
    shear_block_error, CALIBRATION_RANGE,
};
pub use law::{KaoLaw, LawCache};
pub use nodes::{FaceEnd, NodeRow, FREE, INDENTER};
pub use shear_layer::ShearLayer;
