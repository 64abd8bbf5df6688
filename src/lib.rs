//! squama: fish-scale armour on a nonlinear elastic substrate, pushed by a rigid cylinder.
//!
//! Pipeline: scene file ([`scene`]) -> validated model ([`model`]) -> simulation state ->
//! recorders. The thesis' closed-form model lives apart in [`closed_form`], for checks only.

// The summary's `json!` has more keys than the macro's default recursion reaches.
#![recursion_limit = "256"]

pub mod anchor;
pub mod calibrate;
pub mod check;
pub mod closed_form;
pub mod converge;
pub mod error;
pub mod foundation;
pub mod indenter;
pub mod material;
pub mod model;
pub mod output;
pub mod plot;
#[cfg(feature = "rerun")]
pub mod recording;
pub mod run;
pub mod scale;
pub mod scene;
pub mod sim;
pub mod warnings;
