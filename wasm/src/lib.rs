//! talkface engine: makes the mouth of a face in one photo follow a video model,
//! after Huang, "A Study on Automatic Creation of Virtual Faces with Dynamic Mouth
//! Movements from Single Images Using Video Models" (NCTU, 2009).
//!
//! Every algorithm is plain Rust over slices; `wasm_api` is the thin
//! wasm-bindgen layer and is compiled only for `wasm32`.

pub mod error;
pub mod frame;
pub mod points;

// Tracking (thesis ch. 3).
pub mod closed_mouth;
pub mod edges;
/// Detector-guided tracking (§6.2 (1): automatic detection of the feature points).
pub mod guide;
/// Head motion for moving video models (§1.3.2 assumes a head that does not move quickly; §6.2 (4)).
pub mod head_motion;
/// The head's similarity from a face detector's rigid landmarks (guided tracking).
pub mod landmark_head;
pub mod mouth_state;
pub mod ncc;
pub mod ncc_int;
pub mod synth;
pub mod tracker;
pub mod windows;

// Virtual face creation (thesis ch. 4).
pub mod bilinear;
pub mod compose;
pub mod mouth_region;
pub mod quads;
pub mod scaling;
pub mod warp;

#[cfg(target_arch = "wasm32")]
mod wasm_api;
#[cfg(all(target_arch = "wasm32", feature = "bench"))]
mod wasm_bench;

pub use error::CoreError;
pub use frame::{Plane, RgbaView};
pub use points::{MouthPoints, Pt, P};
